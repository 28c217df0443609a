"""Vibration energy E_t (paper eq. 10) and settle detection (eq. 11) from a webcam, an Image topic or a video file; the camera node and the offline measure tool.

The core (this package's plain modules, no rclpy):
    energy.PreprocessConfig, energy.preprocess, energy.frame_energy, energy.EnergyMeter
    settle.SettleDetector, settle.SettleResult
    offline.measure_frames, offline.measure_video
"""
from .energy import EnergyMeter, FrameError, PreprocessConfig, frame_energy, preprocess
from .offline import Measurement, measure_frames, measure_video
from .settle import SettleDetector, SettleResult

__all__ = ['EnergyMeter', 'FrameError', 'PreprocessConfig', 'frame_energy', 'preprocess',
           'Measurement', 'measure_frames', 'measure_video', 'SettleDetector', 'SettleResult']
