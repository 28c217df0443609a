# Everything the optimiser knows about one trial, published and recorded after the trial.

uint8 STATUS_OK = 0                   # the trial ran and gave J_n = t_cy
uint8 STATUS_FAILED = 1               # the trial failed (after retries); told to the optimiser as failed, no J
uint8 STATUS_REJECTED = 2             # the driver refused the request (validation); nothing moved

builtin_interfaces/Time stamp         # wall-clock time at which the record was made
uint32 n                              # 1-based index of the trial in the campaign (paper's n)
uint64 trial_id                       # id passed to RunTrial (unique for ever: see campaign_id)
string campaign_id                    # random id of the campaign (kept across resumes); trial ids are drawn from it
string method                         # optimiser that chose it: proposed, gs1, gs10, ba, pso, sha, ssa
float64 velocity_mm_s                 # maximum TCP velocity eta_vel, mm/s
float64 acceleration_mm_s2            # TCP acceleration = |deceleration| eta_acc, mm/s^2
float64 t_op_s                        # motion time computed from the trapezoidal profiles (eq. 5 corrected), s
float64 t_op_measured_s               # motion time as measured by the driver (start to arrival stamps), s
float64 t_vib_s                       # vibration time measured by the camera (eq. 11), s; NaN if failed
float64 t_cy_s                        # cycle time t_cy = t_op + t_vib (eq. 6), s; NaN if failed
uint8 status                          # one of the STATUS_* constants above
string reason                         # empty when ok; otherwise why the trial failed
uint32 attempts                       # how many RunTrial calls this trial took (1 = no retry)
uint8 run_trial_status                # RunTrial's STATUS_* of the last attempt (softbo_msgs/srv/RunTrial)
float64 acquisition_value             # l_n(s) of the chosen setting at the time it was chosen (eq. 21/24); NaN if n/a
float64 theta                         # theta(n) used for that choice (eq. 23); NaN if n/a
bool delta                            # delta used for that choice (eq. 23): true = LCB, false = mean only
float64 tau_th                        # tau_th drawn for that choice (eq. 23); NaN if n/a
float64 posterior_mean_s              # mu_n(s) at the chosen setting when it was chosen, s; NaN if n/a
float64 posterior_std_s               # sigma_n(s) at the chosen setting when it was chosen, s; NaN if n/a
uint32 count_at_setting               # |J(s)| for this setting after this trial
float64 best_velocity_mm_s            # current s_opt velocity after this trial, mm/s
float64 best_acceleration_mm_s2       # current s_opt acceleration after this trial, mm/s^2
float64 best_mean_t_cy_s              # mean of J(s_opt) after this trial (eq. 27), s
bool done                             # the optimiser's stopping rule fired after this trial
string optimizer_state_json           # the optimiser's serialised state after this trial (for resume)
string motion                         # the motion file JSON sent in RunTrial.motion (docs/motion.md); '' = the plain trapezoid at (v, a)
float64 ringing_frequency_hz          # the camera's ringing frequency estimate of the trial (RunTrial answer), Hz; NaN when not estimated
float64 ringing_damping_ratio         # the camera's ringing damping ratio estimate of the trial; NaN when not estimated
