"""The camera node's parameters as plain data: defaults, ranges, descriptions, when they apply.

Plain Python (no rclpy): node_params.py turns these into rclpy descriptors and callbacks, the
tests and docs/camera.md read them from here. Every parameter is one of
- LIVE: applied at once when changed (`ros2 param set`), after validation;
- BETWEEN: applied when changed, but refused with the reason while a trial is being measured
  (it would change the rule in the middle of a measurement);
- READ_ONLY: needs a restart (the frame source, preprocessing, QoS); `ros2 param set` refuses it.
Numbers given as integers are accepted for floating-point parameters (`-p energy_threshold:=150`).
"""

import math
from dataclasses import dataclass
from typing import Any, Dict, List, Optional, Tuple

LIVE = 'live'
BETWEEN = 'between trials'
READ_ONLY = 'read-only'


@dataclass(frozen=True)
class Spec:
    name: str
    default: Any
    when: str
    description: str
    lo: Optional[float] = None  # numbers: inclusive bounds...
    hi: Optional[float] = None
    lo_open: bool = False  # ...or exclusive at the low end
    choices: Tuple[str, ...] = ()
    unit: str = ''

    @property
    def kind(self) -> type:
        return type(self.default)

    def allowed(self) -> str:
        if self.choices:
            return 'one of ' + ', '.join(repr(c) for c in self.choices)
        if self.lo is None:
            return ''
        low = f'> {self.lo:g}' if self.lo_open else f'>= {self.lo:g}'
        return f'{low} and <= {self.hi:g}' + (f' {self.unit}' if self.unit else '')


def _s(name, default, when, lo, hi, text, lo_open=False, unit='s'):
    return Spec(name, float(default), when, text, lo, hi, lo_open, unit=unit)


SPECS: Tuple[Spec, ...] = (
    _s(
        'energy_threshold',
        150.0,
        BETWEEN,
        0.0,
        1e12,
        'E_th of eq. 11, in grey levels of M_t: settled at the first frame with E_t < E_th. Depends on '
        "resolution, ROI and preprocessing: calibrate it (150 is the paper's value for its 640x360 camera).",
        lo_open=True,
        unit='grey levels',
    ),
    Spec(
        'debounce_frames',
        1,
        BETWEEN,
        'K: settled only after K consecutive frames with E_t < E_th; t_vib is '
        "the stamp of the first of them. 1 = the paper's rule.",
        1,
        1000,
    ),
    _s(
        'min_wait_s',
        0.0,
        BETWEEN,
        0.0,
        3600.0,
        'frames earlier than this after the arrival cannot settle, s',
    ),
    _s(
        'settle_timeout_s',
        10.0,
        BETWEEN,
        0.0,
        3600.0,
        'timed-out Settled when no frame settles within this time after the arrival, counted in frame stamps, '
        "s (0 = never); an armed trial uses the shorter of this and its ArmCamera request's",
    ),
    _s(
        'max_frame_gap_s',
        0.1,
        BETWEEN,
        0.0,
        3600.0,
        'a trial whose settle window (arrival to settle) has an interval between frame stamps longer than this '
        'is INVALID (frames lost: the ringing in the gap was not seen), s; about 3 frame periods',
        lo_open=True,
    ),
    _s(
        'frame_watchdog_s',
        2.0,
        LIVE,
        0.0,
        3600.0,
        'timed-out Settled when no frame stamped at/after the arrival comes in for this long, wall-clock s '
        '(the camera stopped delivering)',
        lo_open=True,
    ),
    _s(
        'expected_fps',
        30.0,
        LIVE,
        0.0,
        10000.0,
        'frame rate the camera should deliver, by the frame stamps, 1/s: a rate below 0.8 of it is warned '
        'about (t_vib is resolved only to the frame interval); 0 = no check',
        unit='1/s',
    ),
    _s(
        'min_frame_rate_hz',
        20.0,
        LIVE,
        0.0,
        10000.0,
        'softbo/arm_camera refuses a trial while frames arrive at a lower rate by their stamps, 1/s '
        '(0 = any rate, but a rate must be known)',
        unit='1/s',
    ),
    _s(
        'max_frame_age_s',
        0.0,
        LIVE,
        0.0,
        3600.0,
        'softbo/arm_camera refuses a trial when the newest frame came in longer ago than this, wall-clock s; '
        '0 = no check (the simulated lab renders frames only while it simulates; with a webcam, 1.0)',
    ),
    Spec(
        'require_arm',
        False,
        LIVE,
        'measure only trials armed through softbo/arm_camera; false: an ARRIVED '
        'for an id that was not armed is measured too (drivers without the handshake)',
    ),
    Spec(
        'publish_always',
        False,
        LIVE,
        'also publish VibrationEnergy (trial_id 0) while no trial is armed',
    ),
    Spec(
        'repeated_frames',
        'auto',
        BETWEEN,
        'an exact repeat of a frame (E_t = 0.0) in a settle window makes the '
        "trial INVALID when the camera has sensor noise: 'auto' learns that from its still frames outside "
        "trials, 'on' assumes it (calibrate writes it when the still hand never gave E_t = 0), 'off' never "
        'checks (a rendered or heavily compressed image)',
        choices=('auto', 'on', 'off'),
    ),
    _s(
        'noise_rms_min',
        0.2,
        BETWEEN,
        0.0,
        1e6,
        'repeated_frames auto: a still frame differing from the previous one by an RMS below this (grey levels) '
        'means the camera may repeat frames legitimately',
        unit='grey levels',
    ),
    _s(
        'max_brightness_change',
        0.25,
        BETWEEN,
        0.0,
        1e6,
        'a frame of the settle window whose mean grey level differs from the last frame before the arrival '
        'by more than this fraction makes the trial INVALID (auto-exposure, lights); 0 = no check',
        unit='',
    ),
    _s(
        'max_changed_fraction',
        0.25,
        BETWEEN,
        0.0,
        1.0,
        'a settling frame of which more than this fraction of the ROI differs from the last frame before the '
        'arrival makes the trial INVALID (an occluder); 0 = no check',
        unit='',
    ),
    _s(
        'changed_level',
        0.06,
        BETWEEN,
        0.0,
        1.0,
        'occluder check: a 32 px wide thumbnail cell differs when it changed by more than this fraction of '
        'full scale (0.06 = 15 grey levels of 255)',
        lo_open=True,
        unit='',
    ),
    _s(
        'max_stray_fraction',
        0.01,
        BETWEEN,
        0.0,
        1.0,
        'a person in view: a frame of the settle window of which more than this fraction of the ROI moved '
        "outside the hand's region (where the frames changed in the first 0.3 s after the arrival, plus one "
        '32 px-thumbnail cell), or a settling frame of which more than this fraction outside it differs from '
        'the last frame before the arrival, makes the trial INVALID; 0 = no check',
        unit='',
    ),
    _s(
        'frame_interval_tolerance',
        0.5,
        BETWEEN,
        0.0,
        1.0,
        'a frame of the settle window stamped less than (1 - this) / expected_fps after the previous one, '
        'or not after it, makes the trial INVALID (frames faster than the camera delivers: a second image '
        'source); 0.5 = half a frame period; 0 = no check (also when expected_fps is 0)',
        unit='',
    ),
    Spec(
        'trusted_image_node',
        'driver',
        READ_ONLY,
        'the only node that may publish on camera/image_raw '
        "(source topic): the camera driver's node, relative to this node's namespace or absolute "
        "(/ns/name); the simulated lab's driver publishes the frames. Another publisher there: no trial "
        'is armed, and a trial it overlaps is INVALID',
    ),
    Spec(
        'trusted_event_node',
        'driver',
        READ_ONLY,
        'the only node that may publish on softbo/motion_event '
        '(the driver), relative or absolute; another publisher there: no trial is armed, and a trial '
        'it overlaps is INVALID',
    ),
    _s(
        'source_resolve_s',
        2.0,
        LIVE,
        0.0,
        3600.0,
        'a publisher on the image or event topic whose node the graph does not name yet holds the settle '
        'while the graph is read again, up to this long (wall-clock s); still unnamed: that trial is '
        'INVALID',
        lo_open=True,
    ),
    Spec(
        'roi',
        [0, 0, 0, 0],
        READ_ONLY,
        'region of interest [x, y, width, height] in px of the camera image; '
        'width/height 0 = to the edge; [0, 0, 0, 0] = the whole frame',
    ),
    Spec(
        'grayscale',
        True,
        READ_ONLY,
        "convert colour frames to one grey channel (the paper's W x H image "
        'M_t); false: E_t sums over the colour channels',
    ),
    Spec(
        'blur',
        0,
        READ_ONLY,
        'Gaussian blur kernel in px (odd) applied after the downscale; 0 = off',
        0,
        99,
    ),
    Spec(
        'downscale',
        1,
        READ_ONLY,
        'integer factor dividing width and height (area average); 1 = off',
        1,
        64,
    ),
    Spec(
        'source',
        'topic',
        READ_ONLY,
        "where frames come from: 'topic' (sensor_msgs/Image on camera/image_raw) "
        "or 'opencv' (parameter device)",
        choices=('topic', 'opencv'),
    ),
    Spec(
        'device',
        '0',
        READ_ONLY,
        "OpenCV source: a V4L2 device index ('0') or path ('/dev/video0'), or a "
        'video file (played at its frame rate)',
    ),
    Spec(
        'capture_width',
        0,
        READ_ONLY,
        'OpenCV device: requested width in px; 0 = device default',
        0,
        16384,
    ),
    Spec(
        'capture_height',
        0,
        READ_ONLY,
        'OpenCV device: requested height in px; 0 = device default',
        0,
        16384,
    ),
    _s(
        'capture_fps',
        0.0,
        READ_ONLY,
        0.0,
        10000.0,
        'OpenCV device: requested frame rate, 1/s; 0 = device default',
        unit='1/s',
    ),
    Spec(
        'video_loop',
        False,
        READ_ONLY,
        'OpenCV video file: start again at the end (stamps keep increasing)',
    ),
    Spec(
        'frame_id',
        'camera',
        READ_ONLY,
        'header.frame_id of VibrationEnergy for OpenCV frames (Image frames keep their own)',
    ),
    Spec(
        'image_qos',
        'sensor_data',
        READ_ONLY,
        "QoS of camera/image_raw: 'sensor_data' (best effort, keep-last "
        "5) or 'reliable' (keep-last 100)",
        choices=('sensor_data', 'reliable'),
    ),
    Spec(
        'calibration_file',
        '',
        READ_ONLY,
        'parameter YAML written by `calibrate`; its energy_threshold (and '
        "repeated_frames) replace the parameters (its preprocessing must match this node's)",
    ),
)
BY_NAME: Dict[str, Spec] = {s.name: s for s in SPECS}
# How `roi` and `device` may be given (an integer device index from the command line, too).
_FREE_TYPES = {'device': (str, int)}


def coerce(name: str, value: Any) -> Tuple[Any, Optional[str]]:
    """(value in the parameter's type, None) or (None, the error): type and range of one value."""
    spec = BY_NAME[name]
    kind = spec.kind
    if name in _FREE_TYPES:
        if isinstance(value, bool) or not isinstance(value, _FREE_TYPES[name]):
            return None, f'{name} must be a string, got {value!r}'
        return str(value), None
    if kind is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            return None, f'{name} must be a number, got {value!r}'
        value = float(value)
    elif kind is int:
        if isinstance(value, bool) or not isinstance(value, int):
            return None, f'{name} must be an integer, got {value!r}'
    elif kind is bool:
        if not isinstance(value, bool):
            return None, f'{name} must be true or false, got {value!r}'
    elif kind is str:
        if not isinstance(value, str):
            return None, f'{name} must be a string, got {value!r}'
    elif kind is list:
        if not isinstance(value, (str, bytes)):
            try:  # rclpy gives integer arrays as array.array
                value = list(value)
            except TypeError:
                pass
        if not (
            isinstance(value, list)
            and len(value) == 4
            and all(isinstance(v, int) and not isinstance(v, bool) and v >= 0 for v in value)
        ):
            return None, f'{name} must be 4 integers >= 0 [x, y, width, height] px, got {value!r}'
    if spec.choices and value not in spec.choices:
        return None, f'{name} must be {spec.allowed()}, got {value!r}'
    if spec.lo is not None:
        ok = (value > spec.lo if spec.lo_open else value >= spec.lo) and value <= spec.hi
        if not (ok and (kind is not float or math.isfinite(value))):
            return None, f'{name} must be {spec.allowed()}, got {value!r}'
    if name in ('trusted_image_node', 'trusted_event_node') and (
        not value.strip() or value.endswith('/')
    ):
        return None, f'{name} must be a node name (e.g. driver or /ns/driver), got {value!r}'
    if name == 'blur' and value % 2 == 0 and value != 0:
        return None, f'blur must be 0 (off) or an odd kernel size in px, got {value}'
    return value, None


def validate(
    values: Dict[str, Any], current: Optional[Dict[str, Any]] = None
) -> Tuple[Dict[str, Any], List[str]]:
    """Coerce and check `values` (a subset of the parameters); relations are checked against
    `current` for the parameters not in `values`. Returns (coerced values, errors)."""
    out, errors = {}, []
    for name, value in values.items():
        if name not in BY_NAME:
            continue
        v, err = coerce(name, value)
        if err:
            errors.append(err)
        else:
            out[name] = v
    merged = {**defaults(), **(current or {}), **out}
    bad = {e.split(' ', 1)[0] for e in errors}
    timeout, wait = merged['settle_timeout_s'], merged['min_wait_s']
    if not {'settle_timeout_s', 'min_wait_s'} & bad and timeout > 0 and wait >= timeout:
        errors.append(f'min_wait_s ({wait:g} s) must be below settle_timeout_s ({timeout:g} s)')
    return out, errors


def defaults() -> Dict[str, Any]:
    return {s.name: s.default for s in SPECS}
