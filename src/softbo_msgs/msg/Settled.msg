# The end of one armed trial's vibration measurement (paper eq. 11), published once per armed trial.

uint8 RESULT_SETTLED = 0              # a frame with E_t < E_th ended the ringing; t_vib_s is valid
uint8 RESULT_TIMED_OUT = 1            # no frame settled within the timeout (or frames stopped coming)
uint8 RESULT_INVALID = 2              # the measurement is not trustworthy (frame gap, repeated frames, brightness jump, occluder); see reason

uint64 trial_id                       # trial this result belongs to
uint8 result                          # one of the RESULT_* constants above
float64 t_vib_s                       # stamp of the settling frame minus the arrival stamp, s; NaN unless result is RESULT_SETTLED
float64 energy                        # E_t of the frame that settled it (below energy_threshold); NaN when timed out
float64 energy_threshold              # E_th in force for this trial, same units as energy
bool timed_out                        # result == RESULT_TIMED_OUT (kept for readers of older bags)
builtin_interfaces/Time stamp         # capture stamp of the settling frame (or of the timeout)
uint32 frames_used                    # frames after arrival that were evaluated for this trial
float64 max_frame_gap_s               # the largest interval between consecutive frames from arrival to the end, s
string reason                         # empty when settled; otherwise why it timed out or is invalid
float64 ringing_frequency_hz          # the ringing's dominant (damped) frequency estimated from this trial's E_t (softbo_camera/ringing.py), Hz; NaN when not estimated
float64 ringing_damping_ratio         # its equivalent viscous damping ratio from the decay of E_t's peaks; NaN when not estimated
