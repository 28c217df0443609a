"""Vibration energy E_t (paper eq. 10) and settle detection (eq. 11) from a webcam, an Image topic or a video file; the camera node and the offline measure tool."""
