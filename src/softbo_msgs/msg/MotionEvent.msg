# A phase change of one trial's motion, published by the driver.

uint8 PHASE_STARTED = 0   # the TCP left P_S for this trial
uint8 PHASE_ARRIVED = 1   # the TCP arrived at P_E; stamp is the arrival time (arms the camera)
uint8 PHASE_HOME = 2      # the TCP is back at P_S and the hand has settled; ready for the next trial
uint8 PHASE_ABORTED = 3   # the trial was aborted (protective stop, error, timeout); see reason

uint64 trial_id                       # id of the trial, as given in the RunTrial request
uint8 phase                           # one of the PHASE_* constants above
builtin_interfaces/Time stamp         # time at which the phase began, in the robot's (or simulation's) clock
string reason                         # empty unless phase is PHASE_ABORTED: why the trial was aborted
