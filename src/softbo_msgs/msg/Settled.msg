# The end of one armed trial's vibration measurement (paper eq. 11), published once per armed trial.

uint64 trial_id                       # trial this result belongs to
float64 t_vib_s                       # stamp of the settling frame minus the arrival stamp, s; NaN when timed out
float64 energy                        # E_t of the frame that settled it (below energy_threshold); NaN when timed out
float64 energy_threshold              # E_th in force for this trial, same units as energy
bool timed_out                        # true when no frame settled within the timeout (or frames stopped coming)
builtin_interfaces/Time stamp         # capture stamp of the settling frame (or of the timeout)
uint32 frames_used                    # frames after arrival that were evaluated for this trial
string reason                         # empty when settled; otherwise why it timed out
