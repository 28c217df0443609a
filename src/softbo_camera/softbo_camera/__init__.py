"""Vibration energy E_t (paper eq. 10) and settle detection (eq. 11) from a webcam, an Image topic or a video file; the camera node and the offline measure tool.

The core (this package's plain modules, no rclpy):
    energy.PreprocessConfig, energy.preprocess, energy.frame_energy, energy.EnergyMeter
    settle.SettleDetector, settle.SettleResult
    quality.QualityLimits (checks against camera failure modes)
    trials.TrialBook (which ARRIVED events are measured), frame_stats.FrameStats
    camera_core.CameraCore (the camera node's behaviour without ROS)
    offline.measure_frames, offline.measure_video
"""

from .energy import EnergyMeter, FrameError, PreprocessConfig, frame_energy, preprocess
from .offline import Measurement, measure_frames, measure_video
from .quality import QualityLimits
from .settle import SettleDetector
from .settle_result import SettleResult
from .trials import TrialBook

__all__ = [
    'EnergyMeter',
    'FrameError',
    'PreprocessConfig',
    'frame_energy',
    'preprocess',
    'Measurement',
    'measure_frames',
    'measure_video',
    'QualityLimits',
    'SettleDetector',
    'SettleResult',
    'TrialBook',
]
