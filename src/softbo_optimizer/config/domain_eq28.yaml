# The search domain S of the paper (eq. 28): 9 velocities x 12 accelerations = 108 settings.
# Velocity is the TCP's maximum speed (mm/s); acceleration is used for acceleration and
# deceleration alike (paper eq. 7) (mm/s^2). max - min must be a multiple of step.
velocity_mm_s: {min: 100, max: 900, step: 100}
acceleration_mm_s2: {min: 1500, max: 3700, step: 200}
# How the GP scales settings before its kernel (gamma = 0.7 is a length in these units):
# unit (each axis to [0, 1], default), index (grid steps), none (raw units).
scaling: unit
