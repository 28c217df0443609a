# Vibration energy E_t of one camera frame (paper eq. 10), published by the camera node.

std_msgs/Header header                # stamp: capture time of the frame; frame_id: the camera's frame
uint64 trial_id                       # trial that armed the camera; 0 when not armed (free-running output)
float64 energy                        # E_t = sqrt(sum over the ROI of (M_t - M_{t-1})^2), grey levels (dimensionless)
uint64 frame_index                    # index of the frame since the camera node started, 0-based
float64 time_since_arrival_s          # frame stamp minus the arrival stamp of the armed trial, s; NaN when not armed
