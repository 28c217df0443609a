# Parameters of the optimize node (ros__parameters format; one file can configure every node).
#   ros2 run softbo_optimizer optimize --ros-args --params-file config/optimize.yaml
# Every parameter has a default and a description: `ros2 param describe /optimize <name>`.
# `/**/optimize` matches the node in any namespace (a bare `optimize:` key would not match
# /cell2/optimize), and a later `-p name:=value` still wins (docs/campaigns.md, Parameters).
# Live parameters (the caps, retries and waits) can be changed with `ros2 param set`; the
# others are read-only once the node runs.
"/**/optimize":
  ros__parameters:
    space: grid                 # grid (the paper's (v, a)) or extended (input shapers too, docs/motion.md)
    method: proposed            # proposed (the paper's), gs1, gs10, ba, pso, sha, ssa, nbo
    seed: 0                     # the optimiser's numpy Generator seed (>= 0)

    # The search grid S (paper eq. 28). Or give domain_file: a YAML with
    # velocity_mm_s: {min, max, step} and acceleration_mm_s2: {min, max, step}.
    domain_file: ""
    domain:
      velocity_min_mm_s: 100.0
      velocity_max_mm_s: 900.0
      velocity_step_mm_s: 100.0
      acceleration_min_mm_s2: 1500.0
      acceleration_max_mm_s2: 3700.0
      acceleration_step_mm_s2: 200.0
      scaling: unit             # GP coordinates: unit (each axis to [0, 1]), index or none

    # Method options override the method's defaults (see docs/optimizer.md), e.g. for proposed:
    # options:
    #   beta: 30.0
    #   tau: 100.0
    #   gamma: 0.7
    #   noise_var: 0.1
    #   m_th: 10

    bag_path: ""                # new bag directory; "" = runs/<UTC time>/campaign
    resume_bag: ""              # an earlier campaign's bag to continue (same method and domain)
    result_file: ""             # "" = <bag directory>_result.json
    max_trials: 0               # cap on trials, failed ones included (0 = none)
    max_time_s: 0.0             # cap on campaign time, s (0 = none)
    retries: 2                  # extra attempts of a failed trial, each with a fresh trial id
    retry_delay_s: 2.0          # wait before each retry, s
    pause_poll_s: 2.0           # robot not ready / driver busy: pause the campaign, ask again this often, s
    max_pause_s: 0.0            # after this long paused, refusals count as failed attempts (0 = wait for a person)
    driver_lost_s: 3.0          # a trial whose driver vanished (or restarted) this long is failed and retried, s
    recording_wait_s: 5.0       # before each trial, wait this long at most for the bag's subscriptions to match, s
    service_wait_s: 30.0        # wait for the driver's softbo/run_trial service, s
    trial_timeout_s: 300.0      # longest wait for one RunTrial answer, s
    record_images: false        # also record camera images (large)
    image_topic: camera/image_raw
    image_qos: sensor_data      # sensor_data or reliable
