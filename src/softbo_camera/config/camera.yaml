# Defaults of the softbo camera node (the paper's method: grey M_t, whole frame, no blur or
# downscale, K = 1). Load with --ros-args --params-file; every key is documented by
# `ros2 param describe /camera <name>` and in docs/camera.md.
camera:
  ros__parameters:
    energy_threshold: 150.0     # E_th (eq. 11), grey levels; the paper's value at 640x360: calibrate yours
    debounce_frames: 1          # K consecutive frames below E_th; t_vib = stamp of the first of them
    min_wait_s: 0.0             # s after arrival before a frame may settle
    settle_timeout_s: 10.0      # s of frame stamps after arrival; 0 = never
    frame_watchdog_s: 2.0       # wall-clock s without a frame of the armed trial -> timed out
    expected_fps: 30.0          # 1/s by frame stamps; below 0.8 of it a warning (lost frames?); 0 = off
    max_frame_gap_s: 0.1        # s; a longer frame interval in a settle window -> INVALID (about 3 frame periods)
    min_frame_rate_hz: 20.0     # 1/s; softbo/arm_camera refuses a trial below it; 0 = any rate
    max_frame_age_s: 0.0        # wall-clock s; arm_camera refuses when the newest frame is older; 0 = off (webcam: 1.0)
    require_arm: false          # true: measure only trials armed through softbo/arm_camera
    repeated_frames: auto       # auto | on | off: E_t = 0.0 exactly on a noisy camera -> INVALID
    noise_rms_min: 0.2          # grey levels; auto: a still frame differing less = the camera may repeat frames
    max_brightness_change: 0.25 # fraction of the pre-arrival mean grey level; 0 = off
    max_changed_fraction: 0.25  # fraction of the ROI differing at the settle (occluder); 0 = off
    changed_level: 0.06         # fraction of full scale by which a thumbnail cell differs
    max_stray_fraction: 0.01    # fraction of the ROI moving/changed outside the hand's region (a person); 0 = off
    frame_interval_tolerance: 0.5  # frames closer than (1 - this) / expected_fps in a trial -> INVALID; 0 = off
    trusted_image_node: driver  # the only node that may publish camera/image_raw (the simulated lab's driver)
    trusted_event_node: driver  # the only node that may publish softbo/motion_event
    source_resolve_s: 2.0       # wall-clock s a settle waits for an unnamed publisher to be named
    roi: [0, 0, 0, 0]           # x, y, width, height px; 0 width/height = to the edge
    grayscale: true             # colour -> one grey channel (the paper's W x H image)
    blur: 0                     # Gaussian kernel px (odd), 0 = off
    downscale: 1                # integer factor, 1 = off
    source: topic               # topic (camera/image_raw) | opencv (device)
    device: "0"                 # opencv: V4L2 index or path, or a video file
    capture_width: 0            # opencv device: px, 0 = device default (the paper: 640)
    capture_height: 0           # opencv device: px, 0 = device default (the paper: 360)
    capture_fps: 0.0            # opencv device: 1/s, 0 = device default (the paper: 30)
    video_loop: false
    frame_id: camera
    image_qos: sensor_data      # sensor_data (best effort, depth 5) | reliable (depth 100)
    publish_always: false       # also publish E_t (trial_id 0) while not armed
    calibration_file: ""        # YAML from `calibrate`; its energy_threshold wins
