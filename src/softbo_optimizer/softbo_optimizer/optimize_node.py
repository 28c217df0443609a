"""The `optimize` node: a live campaign through the driver's RunTrial service, into a bag.

    ros2 run softbo_optimizer optimize --ros-args --params-file config/optimize.yaml
    ros2 run softbo_optimizer optimize --ros-args -p method:=ba -p max_trials:=20
    ros2 run softbo_optimizer optimize --ros-args -p resume_bag:=runs/<ts>/campaign

A thin adapter over campaign.Campaign (the loop) and bag.BagWriter (the recording): it reads
the parameters, waits for the driver, turns RunTrial calls into TrialResults and
TrialOutcomes into TrialRecord messages (published on softbo/trials and written to the bag,
flushed to disk before the next trial), and records softbo/motion_event, softbo/energy,
softbo/settled (and camera images if asked) as they arrive.

SIGINT (Ctrl-C) and SIGTERM stop the campaign after the trial in progress, which is finished
and recorded; a second signal abandons the trial in progress (it is not recorded; resume
repeats the decision). Exit codes: 0 finished or stopped on request, 2 bad parameters or bag,
3 driver not available, 1 anything else.
"""
import datetime
import json
import math
import os
import signal
import sys
import threading
import time

import rclpy
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message
from rclpy.signals import SignalHandlerOptions
from rcl_interfaces.msg import ParameterDescriptor
from sensor_msgs.msg import Image
from softbo_msgs.msg import MotionEvent, Settled, TrialRecord, VibrationEnergy
from softbo_msgs.srv import RunTrial

from . import campaign_bag
from .bag import BagWriter, BagWriteError
from .bag import qos as bag_qos
from .bag.repair import RepairError, complete_file
from .campaign import AbortCampaign, Campaign, TrialResult, campaign_result, progress_line
from .core.domain import Domain
from .core.methods import METHODS, default_options, load_optimizer, make_optimizer

EXIT_OK, EXIT_FAILURE, EXIT_CONFIG, EXIT_NO_DRIVER = 0, 1, 2, 3

# The driver answers a request its validation refuses with "rejected: <broken limit>"
# (nothing moved). That is not retried: the same request would be refused again.
REJECTION_PREFIX = 'rejected'


class ConfigError(Exception):
    """A parameter or bag that cannot be used; the message says what and what is allowed."""


class DriverUnavailable(AbortCampaign):
    """The RunTrial service is not there (at start, or it went away)."""


class Aborted(AbortCampaign):
    """A second stop signal: abandon the trial in progress."""


def to_ros_qos(q: bag_qos.Qos) -> QoSProfile:
    return QoSProfile(
        history=HistoryPolicy.KEEP_ALL if q.history == 'keep_all' else HistoryPolicy.KEEP_LAST,
        depth=max(1, q.depth),
        reliability=(ReliabilityPolicy.BEST_EFFORT if q.reliability == 'best_effort'
                     else ReliabilityPolicy.RELIABLE),
        durability=(DurabilityPolicy.TRANSIENT_LOCAL if q.durability == 'transient_local'
                    else DurabilityPolicy.VOLATILE))


def to_trial_record(o) -> TrialRecord:
    msg = TrialRecord()
    msg.stamp.sec, msg.stamp.nanosec = divmod(int(o.stamp_ns), 1_000_000_000)
    for name in campaign_bag.TRIAL_FIELDS:
        value = getattr(o, name)
        if name in ('velocity_mm_s', 'acceleration_mm_s2', 't_op_s', 't_op_measured_s',
                    't_vib_s', 't_cy_s', 'acquisition_value', 'theta', 'tau_th',
                    'posterior_mean_s', 'posterior_std_s', 'best_velocity_mm_s',
                    'best_acceleration_mm_s2', 'best_mean_t_cy_s'):
            value = float(value)
        setattr(msg, name, value)
    return msg


def _descriptor(text, **kw):
    # Dynamic typing: rclpy would refuse `max_time_s:=5` (an integer for a double) with a
    # traceback; config() converts and checks every value itself and says what is allowed.
    kw.setdefault('dynamic_typing', True)
    return ParameterDescriptor(description=text, **kw)


class OptimizeNode(Node):

    def __init__(self, **kwargs):
        super().__init__('optimize', **kwargs)
        self._declare_parameters()
        self.stop_requested = threading.Event()
        self.abort_requested = threading.Event()
        self.writer = None
        self.client = None
        self._topic_of = {}   # subscribed name -> resolved name in the bag
        self._group = ReentrantCallbackGroup()
        # Created at once, so that subscribers have matched by the first trial.
        self.trials_pub = self.create_publisher(TrialRecord, 'softbo/trials',
                                                to_ros_qos(bag_qos.TRIALS))

    # ------------------------------------------------------------------ parameters
    def _declare_parameters(self):
        self._defaults = {}

        def d(name, default, descriptor):
            self._defaults[name] = default
            self.declare_parameter(name, default, descriptor)
        d('method', 'proposed', _descriptor(
            f'optimisation method: one of {", ".join(METHODS)} (proposed = the paper\'s)'))
        d('seed', 0, _descriptor('seed of the optimiser\'s numpy Generator (>= 0); the same seed '
                                 'and results give the same decisions'))
        d('domain_file', '', _descriptor(
            'YAML file with velocity_mm_s: {min, max, step} and acceleration_mm_s2: {min, max, '
            'step} (and optional scaling); empty = the domain.* parameters'))
        d('domain.velocity_min_mm_s', 100.0, _descriptor('smallest TCP velocity tried, mm/s'))
        d('domain.velocity_max_mm_s', 900.0, _descriptor('largest TCP velocity tried, mm/s'))
        d('domain.velocity_step_mm_s', 100.0, _descriptor('velocity grid step, mm/s'))
        d('domain.acceleration_min_mm_s2', 1500.0, _descriptor('smallest acceleration, mm/s^2'))
        d('domain.acceleration_max_mm_s2', 3700.0, _descriptor('largest acceleration, mm/s^2'))
        d('domain.acceleration_step_mm_s2', 200.0, _descriptor('acceleration grid step, mm/s^2'))
        d('domain.scaling', 'unit', _descriptor('GP coordinates: unit, index or none'))
        d('bag_path', '', _descriptor(
            'bag directory to create (must not exist); empty = runs/<UTC time>/campaign'))
        d('resume_bag', '', _descriptor(
            'bag of an earlier campaign to continue (same method and domain); the campaign goes '
            'on in the next file of that bag directory'))
        d('max_trials', 0, _descriptor('stop after this many trials, failed ones included, '
                                       'counted over the whole campaign (0 = no cap)'))
        d('max_time_s', 0.0, _descriptor('stop starting trials after this long, s (0 = no cap)'))
        d('retries', 2, _descriptor('extra RunTrial calls for a failed trial, each with a fresh '
                                    'trial id, before it is told as failed (>= 0)'))
        d('service_wait_s', 30.0, _descriptor(
            'how long to wait for the driver\'s softbo/run_trial service, s'))
        d('trial_timeout_s', 300.0, _descriptor('longest wait for one RunTrial answer, s'))
        d('pause_poll_s', 2.0, _descriptor(
            'while the driver says the robot is not ready (a protective stop) or busy, ask again '
            'this often, s (> 0); such refusals pause the campaign and use up no retry'))
        d('max_pause_s', 0.0, _descriptor(
            'after this long paused, refusals count as failed attempts again, s (0 = wait as long '
            'as it takes for a person to clear the stop)'))
        d('driver_lost_s', 3.0, _descriptor(
            'a trial whose driver has had no RunTrial server for this long, or whose driver node '
            'restarted, is failed (its answer is lost) and retried, s (> 0)'))
        d('retry_delay_s', 2.0, _descriptor(
            'wait before retrying a failed attempt, s (a driver still finishing a timed-out '
            'trial answers "busy" meanwhile)'))
        d('record_images', False, _descriptor('also record the camera images (large)'))
        d('image_topic', 'camera/image_raw', _descriptor('image topic recorded if record_images'))
        d('image_qos', 'sensor_data', _descriptor('QoS of image_topic: sensor_data or reliable'))
        d('result_file', '', _descriptor(
            'where to save the result JSON; empty = <bag directory>_result.json beside the bag'))
        method = self.get_parameter('method').value
        if method in METHODS:
            for name, default in default_options(method).items():
                if default is None:
                    continue
                self.declare_parameter(f'options.{name}', default, _descriptor(
                    f'{method} option {name} (default {default!r})'))

    def _p(self, name):
        value = self.get_parameter(name).value
        if name in self._defaults:
            return _coerce_parameter(name, value, self._defaults[name])
        return value

    def config(self) -> dict:
        """Validated configuration; ConfigError names the parameter and what is allowed."""
        method = self._p('method')
        if method not in METHODS:
            raise ConfigError(f'method {method!r} is not one of {", ".join(METHODS)}')
        seed = self._p('seed')
        if not isinstance(seed, int) or seed < 0:
            raise ConfigError(f'seed must be an integer >= 0, got {seed!r}')
        if self._p('domain_file'):
            try:
                domain = Domain.from_config(self._p('domain_file'))
            except ValueError as error:
                raise ConfigError(f'domain_file: {error}') from None
        else:
            try:
                domain = Domain.from_mapping({
                    'velocity_mm_s': {'min': self._p('domain.velocity_min_mm_s'),
                                      'max': self._p('domain.velocity_max_mm_s'),
                                      'step': self._p('domain.velocity_step_mm_s')},
                    'acceleration_mm_s2': {'min': self._p('domain.acceleration_min_mm_s2'),
                                           'max': self._p('domain.acceleration_max_mm_s2'),
                                           'step': self._p('domain.acceleration_step_mm_s2')},
                    'scaling': self._p('domain.scaling')}, source='domain.* parameters')
            except ValueError as error:
                raise ConfigError(str(error)) from None
        overrides = getattr(self, '_parameter_overrides', {}) or {}
        unknown = sorted(k for k in overrides if k.startswith(('options.', 'domain.'))
                         and not self.has_parameter(k))
        if unknown:
            known = sorted(n for n in self._parameters if n.startswith(('options.', 'domain.')))
            raise ConfigError(f'unknown parameter(s) {unknown} for method {method}; allowed: '
                              f'{", ".join(known)}')
        defaults = default_options(method)
        options = {}
        for name, default in defaults.items():
            if default is None or not self.has_parameter(f'options.{name}'):
                continue
            value = self._p(f'options.{name}')
            if value != default:
                options[name] = _coerce_option(name, value, default)
        try:
            make_optimizer(method, domain, seed=seed, **options)
        except (ValueError, TypeError) as error:
            raise ConfigError(f'options for {method}: {error}') from None
        resume = self._p('resume_bag')
        if resume and os.path.isfile(resume):
            raise ConfigError(f'resume_bag must be the bag directory (the one with '
                              f'metadata.yaml), not the file {resume}')
        if self._p('resume_bag') and self._p('bag_path'):
            raise ConfigError('give bag_path or resume_bag, not both: a resumed campaign goes on '
                              'in the next file of its own bag directory')
        checks = [('max_trials', lambda v: isinstance(v, int) and v >= 0, 'an integer >= 0'),
                  ('max_time_s', lambda v: _num(v) and v >= 0, 'a number >= 0 s'),
                  ('retries', lambda v: isinstance(v, int) and 0 <= v <= 100, 'an integer 0..100'),
                  ('service_wait_s', lambda v: _num(v) and v > 0, 'a number > 0 s'),
                  ('trial_timeout_s', lambda v: _num(v) and v > 0, 'a number > 0 s'),
                  ('retry_delay_s', lambda v: _num(v) and v >= 0, 'a number >= 0 s'),
                  ('pause_poll_s', lambda v: _num(v) and v > 0, 'a number > 0 s'),
                  ('max_pause_s', lambda v: _num(v) and v >= 0, 'a number >= 0 s'),
                  ('driver_lost_s', lambda v: _num(v) and v > 0, 'a number > 0 s'),
                  ('image_qos', lambda v: v in ('sensor_data', 'reliable'),
                   'sensor_data or reliable')]
        for name, ok, allowed in checks:
            if not ok(self._p(name)):
                raise ConfigError(f'{name} must be {allowed}, got {self._p(name)!r}')
        return {'method': method, 'seed': seed, 'domain': domain, 'options': options,
                'max_trials': self._p('max_trials'), 'max_time_s': float(self._p('max_time_s')),
                'retries': self._p('retries'), 'bag_path': self._p('bag_path'),
                'resume_bag': self._p('resume_bag'),
                'service_wait_s': float(self._p('service_wait_s')),
                'trial_timeout_s': float(self._p('trial_timeout_s')),
                'retry_delay_s': float(self._p('retry_delay_s')),
                'pause_poll_s': float(self._p('pause_poll_s')),
                'max_pause_s': float(self._p('max_pause_s')),
                'driver_lost_s': float(self._p('driver_lost_s')),
                'record_images': bool(self._p('record_images')),
                'image_topic': self._p('image_topic'), 'image_qos': self._p('image_qos'),
                'result_file': self._p('result_file')}

    # ------------------------------------------------------------------ recording
    def open_bag(self, cfg: dict, previous: 'campaign_bag.CampaignBag', custom_data: dict):
        """Create the bag (or its next file) and the topics; nothing is written before this."""
        if previous is not None:
            bag_dir = previous.reader.bag_dir
            self.writer = BagWriter(bag_dir, custom_data=previous.reader.custom_data(),
                                    previous_files=previous.reader.file_stats(),
                                    previous_topics=list(previous.reader.topics().values()))
        else:
            bag_dir = cfg['bag_path'] or os.path.join(
                'runs', datetime.datetime.now(datetime.timezone.utc).strftime('%Y%m%dT%H%M%SZ'),
                'campaign')
            self.writer = BagWriter(bag_dir, custom_data=custom_data)
        return self.writer.bag_dir

    def start_recording(self, cfg):
        self.trials_topic = self.trials_pub.topic_name
        self.writer.add_topic(self.trials_topic, 'softbo_msgs/msg/TrialRecord',
                              [bag_qos.TRIALS])
        topics = [('softbo/motion_event', MotionEvent, 'softbo_msgs/msg/MotionEvent',
                   bag_qos.MOTION_EVENT),
                  ('softbo/energy', VibrationEnergy, 'softbo_msgs/msg/VibrationEnergy',
                   bag_qos.ENERGY),
                  ('softbo/settled', Settled, 'softbo_msgs/msg/Settled', bag_qos.SETTLED)]
        if cfg['record_images']:
            q = (bag_qos.IMAGE_SENSOR_DATA if cfg['image_qos'] == 'sensor_data'
                 else bag_qos.IMAGE_RELIABLE)
            topics.append((cfg['image_topic'], Image, 'sensor_msgs/msg/Image', q))
        self._subs = []
        for name, cls, type_name, q in topics:
            sub = self.create_subscription(cls, name, self._recorder(name), to_ros_qos(q),
                                           raw=True, callback_group=self._group)
            # Register under the resolved (absolute) name, as rosbag2 does.
            self.writer.add_topic(sub.topic_name, type_name, [q])
            self._subs.append(sub)
            self._topic_of[name] = sub.topic_name

    def _recorder(self, name):
        def on_message(data, info):
            writer = self.writer
            if writer is None:
                return
            publish_ns = info.get('source_timestamp') if isinstance(info, dict) else None
            try:
                writer.write(self._topic_of[name], data, time.time_ns(),
                             publish_time_ns=publish_ns or None)
            except BagWriteError:
                pass  # the bag was closed while a late message arrived
        return on_message

    def record(self, outcome):
        msg = to_trial_record(outcome)
        data = serialize_message(msg)
        self.writer.write(self.trials_topic, data, outcome.stamp_ns)
        self.writer.flush()  # on disk (fsync) before the next trial
        self.trials_pub.publish(msg)
        print(progress_line(outcome), flush=True)

    # ------------------------------------------------------------------ the driver
    def wait_for_driver(self, timeout_s: float):
        if self.client is None:
            self.client = self.create_client(RunTrial, 'softbo/run_trial',
                                             callback_group=self._group)
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if self.abort_requested.is_set() or self.stop_requested.is_set():
                raise Aborted('stopped while waiting for the driver')
            if self.client.wait_for_service(timeout_sec=0.2):
                return
        raise DriverUnavailable(
            f'the driver\'s service {self.client.srv_name} did not appear within {timeout_s:g} s '
            '(is the driver running, in the same ROS_DOMAIN_ID and namespace?)')

    def _driver_endpoints(self):
        """{node name: endpoint gids} of the publishers of softbo/motion_event (the driver's)."""
        out = {}
        try:
            infos = self.get_publishers_info_by_topic(self.resolve_topic_name('softbo/motion_event'))
        except Exception:  # the graph is advisory here; never fail a trial because of it
            return out
        for info in infos:
            name = (info.node_namespace.rstrip('/') + '/' + info.node_name)
            out.setdefault(name, set()).add(bytes(info.endpoint_gid))
        return out

    def run_trial_call(self, cfg):
        def run(trial_id, setting):
            if not self.client.service_is_ready():
                self.wait_for_driver(cfg['service_wait_s'])  # DriverUnavailable ends the campaign
            request = RunTrial.Request(trial_id=int(trial_id),
                                       velocity_mm_s=float(setting[0]),
                                       acceleration_mm_s2=float(setting[1]))
            done = threading.Event()
            drivers_before = self._driver_endpoints()
            future = self.client.call_async(request)
            future.add_done_callback(lambda _f: done.set())
            deadline = time.monotonic() + cfg['trial_timeout_s']
            no_server_since = None
            next_check = time.monotonic() + 1.0
            while not done.wait(0.1):
                if self.abort_requested.is_set():
                    future.cancel()
                    raise Aborted('stopped twice: trial in progress abandoned')
                now = time.monotonic()
                if now > deadline:
                    future.cancel()
                    return TrialResult(success=False, message=(
                        'no RunTrial answer within trial_timeout_s = '
                        f'{cfg["trial_timeout_s"]:g} s'))
                if now < next_check:
                    continue
                next_check = now + 1.0
                # A driver that died takes its answer with it: notice it (no server, or the
                # same driver node back with a new identity) instead of waiting out the timeout.
                if self.client.service_is_ready():
                    no_server_since = None
                else:
                    no_server_since = no_server_since or now
                restarted = _restarted(drivers_before, self._driver_endpoints())
                if restarted or (no_server_since and now - no_server_since >= cfg['driver_lost_s']):
                    future.cancel()
                    what = (f'the driver node {restarted} restarted' if restarted
                            else 'the driver\'s RunTrial server went away')
                    return TrialResult(success=False, message=(
                        f'{what} during trial {trial_id}: its answer is lost'))
            response = future.result()
            if response is None:
                return TrialResult(success=False, message='RunTrial call failed (no response)')
            rejected = (not response.success and not _moved(response)
                        and response.message.lower().startswith(REJECTION_PREFIX))
            return TrialResult(success=bool(response.success), message=response.message,
                               t_op_s=response.t_op_s, t_op_measured_s=response.t_op_measured_s,
                               t_vib_s=response.t_vib_s, t_cy_s=response.t_cy_s,
                               rejected=rejected)
        return run


def _announce_pause(cfg):
    def announce(n, reason):
        # A busy driver is finishing a trial of its own (one a killed optimiser left behind):
        # nothing to do at the robot, unlike a stop.
        todo = ('Waiting for it to finish that trial' if reason.lower().startswith('busy:')
                else 'Clear it at the robot (e.g. release the protective stop)')
        print(f'campaign paused before trial n={n}: the driver says "{reason}". Nothing moved. '
              f'{todo}; asking again every '
              f'{cfg["pause_poll_s"]:g} s' + (f' for up to {cfg["max_pause_s"]:g} s'
                                              if cfg['max_pause_s'] else '') + '.', flush=True)
    return announce


def _announce_resume(n, paused_s):
    print(f'campaign resumed: the driver accepted trial n={n} after {paused_s:.1f} s paused',
          flush=True)


def _restarted(before, now):
    """Name of a node that published softbo/motion_event before and does so now under a new
    identity (a restarted driver), or None."""
    for name, gids in now.items():
        if name in before and gids - before[name]:
            return name
    return None


def _moved(response) -> bool:
    t = response.t_op_measured_s
    return isinstance(t, float) and math.isfinite(t) and t > 0


def _num(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _coerce_parameter(name, value, default):
    try:
        return _coerce_option(name, value, default)
    except ConfigError:
        raise ConfigError(f'{name} must be {_KIND[type(default)]} (like its default '
                          f'{default!r}), got {value!r}') from None


_KIND = {bool: 'true or false', int: 'an integer', float: 'a number', str: 'a string'}


def _coerce_option(name, value, default):
    try:
        if isinstance(default, bool):
            if isinstance(value, bool):
                return value
            raise TypeError
        if isinstance(default, int):
            if isinstance(value, float) and value.is_integer():
                return int(value)
            if isinstance(value, int) and not isinstance(value, bool):
                return value
            raise TypeError
        if isinstance(default, float):
            if isinstance(value, (int, float)) and not isinstance(value, bool):
                return float(value)
            raise TypeError
        if isinstance(default, str):
            if isinstance(value, str):
                return value
            raise TypeError
    except TypeError:
        raise ConfigError(f'options.{name} must be {_KIND[type(default)]} '
                          f'like its default {default!r}, got {value!r}') from None
    return value


def _complete_cut_files(previous, path, log):
    """Give the files a crash cut short their summary and footer (bag/repair.py), so every
    rosbag2 tool opens the continued bag; the trials in them are unchanged."""
    for file_path in previous.reader.truncated:
        try:
            kept = complete_file(file_path)
        except RepairError as error:
            log.warning(f'{error}; softbo reads it as it is')
            continue
        if kept:
            print(f'optimize: {os.path.basename(file_path)} was cut short by a crash; '
                  f'completed it with its summary ({kept} messages, all kept)', flush=True)
    return campaign_bag.read_campaign_bag(path)


def _log_failed_attempt(cfg):
    def log(n, attempt, trial_id, result):
        more = (f'; retrying in {cfg["retry_delay_s"]:g} s' if attempt <= cfg['retries']
                else '; no retry left')
        print(f'attempt {attempt} of trial n={n} (id {trial_id}) failed: {result.message}{more}',
              flush=True)
    return log


def _result_path(cfg, bag_dir):
    if cfg['result_file']:
        return cfg['result_file']
    return os.path.normpath(bag_dir) + '_result.json'


def _save_json_atomically(path, data):
    tmp = path + '.tmp'
    with open(tmp, 'w', encoding='utf-8') as f:
        json.dump(data, f, indent=2, allow_nan=False, default=str)
        f.write('\n')
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def run_campaign(node: OptimizeNode) -> int:
    log = node.get_logger()
    try:
        cfg = node.config()
    except ConfigError as error:
        print(f'optimize: bad parameter: {error}', file=sys.stderr, flush=True)
        return EXIT_CONFIG
    method, domain = cfg['method'], cfg['domain']
    previous = None
    if cfg['resume_bag']:
        try:
            previous = campaign_bag.read_campaign_bag(cfg['resume_bag'])
            campaign_bag.check_resumable(previous, method, domain.to_dict(), cfg['resume_bag'])
            optimizer = load_optimizer(previous.last_state)
        except (campaign_bag.CampaignBagError, ValueError, KeyError) as error:
            print(f'optimize: cannot resume: {error}', file=sys.stderr, flush=True)
            return EXIT_CONFIG
        if previous.description.get('seed') != cfg['seed'] or (
                previous.description.get('options') != cfg['options']):
            log.warning(
                'resume_bag was recorded with seed %r and options %r; continuing with the '
                'recorded ones (the configured seed %r and options %r are ignored)' % (
                    previous.description.get('seed'), previous.description.get('options'),
                    cfg['seed'], cfg['options']))
        first_n = len(previous.trials) + 1
        custom_data = None
    else:
        optimizer = make_optimizer(method, domain, seed=cfg['seed'], **cfg['options'])
        first_n = 1
        custom_data = {campaign_bag.CAMPAIGN_KEY: campaign_bag.describe(
            method, cfg['seed'], cfg['options'], optimizer.state_dict())}

    # The driver first: with no driver, no bag is created and nothing is touched.
    try:
        node.wait_for_driver(cfg['service_wait_s'])
    except DriverUnavailable as error:
        print(f'optimize: {error}', file=sys.stderr, flush=True)
        return EXIT_NO_DRIVER
    except Aborted:
        print('optimize: stopped before the campaign started', flush=True)
        return EXIT_OK
    if previous is not None and previous.reader.truncated:
        previous = _complete_cut_files(previous, cfg['resume_bag'], log)
    try:
        bag_dir = node.open_bag(cfg, previous, custom_data)
    except (BagWriteError, OSError) as error:
        print(f'optimize: cannot write the bag: {error}', file=sys.stderr, flush=True)
        return EXIT_CONFIG
    node.start_recording(cfg)
    print(f'optimize: {method} over {domain!r}, seed {cfg["seed"]}; '
          f'bag {bag_dir} (file {node.writer.file_name})'
          + (f', resuming after trial {first_n - 1}' if previous else ''), flush=True)

    campaign = Campaign(
        optimizer, node.run_trial_call(cfg), node.record, method=method,
        trial_ids=campaign_bag.trial_id_sequence(node.writer.index), first_n=first_n,
        max_trials=cfg['max_trials'], max_time_s=cfg['max_time_s'], retries=cfg['retries'],
        retry_delay_s=cfg['retry_delay_s'], sleep=node.abort_requested.wait,
        pause_poll_s=cfg['pause_poll_s'], max_pause_s=cfg['max_pause_s'],
        on_pause=_announce_pause(cfg), on_resume=_announce_resume,
        should_stop=node.stop_requested.is_set, on_failed_attempt=_log_failed_attempt(cfg))
    code = EXIT_OK
    try:
        campaign.run()
        stop_reason = campaign.stop_reason
    except Aborted as error:
        stop_reason = str(error)
    except DriverUnavailable as error:
        stop_reason = f'driver went away: {error}'
        print(f'optimize: {error}', file=sys.stderr, flush=True)
        code = EXIT_NO_DRIVER
    finally:
        # Late messages of the last trial (the camera's energy trace) go in too.
        time.sleep(0.2)
        writer, node.writer = node.writer, None
        writer.close()

    result = campaign_result(optimizer, method, stop_reason, trials=campaign.n)
    data = result.to_dict()
    data.update(bag=bag_dir, seed=cfg['seed'] if previous is None else
                previous.description.get('seed'), domain=domain.to_dict())
    for line in result.summary_lines():
        print(line, flush=True)
    path = _result_path(cfg, bag_dir)
    try:
        _save_json_atomically(path, data)
        print(f'  result saved to {path}', flush=True)
    except OSError as error:
        print(f'optimize: cannot save the result to {path}: {error}', file=sys.stderr)
        code = code or EXIT_FAILURE
    return code


def main(args=None):
    if args is None:
        args = sys.argv
    if any(a in ('-h', '--help') for a in args[1:]) and '--ros-args' not in args:
        print(__doc__.strip().replace('\n    ', '\n  '))
        print('\nusage: optimize [--ros-args -p NAME:=VALUE ... | --params-file FILE]\n'
              'parameters: see config/optimize.yaml and docs/campaigns.md')
        return EXIT_OK
    try:
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
        node = OptimizeNode()
    except Exception as error:  # bad --ros-args or params file: say so, no traceback
        print(f'optimize: bad arguments or parameters: {error}', file=sys.stderr, flush=True)
        rclpy.try_shutdown()
        return EXIT_CONFIG

    def on_signal(signum, _frame):
        if node.stop_requested.is_set():
            node.abort_requested.set()
            print(f'optimize: {signal.Signals(signum).name} again: abandoning the trial in '
                  'progress', flush=True)
        else:
            node.stop_requested.set()
            print(f'optimize: {signal.Signals(signum).name}: stopping after the current trial '
                  '(again to abandon it)', flush=True)
    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)

    executor = MultiThreadedExecutor(num_threads=3)
    executor.add_node(node)
    spinner = threading.Thread(target=_spin, args=(executor,), daemon=True)
    spinner.start()
    try:
        code = run_campaign(node)
    except Exception as error:  # last resort: say what happened, keep the bag closed
        print(f'optimize: failed: {type(error).__name__}: {error}', file=sys.stderr, flush=True)
        if node.writer is not None:
            node.writer.close()
        code = EXIT_FAILURE
    finally:
        # Stop spinning and wait for the spinner before anything is destroyed: a thread still
        # inside the executor when the process exits aborts it (C++ std::terminate).
        executor.shutdown(timeout_sec=2.0)
        spinner.join(timeout=5.0)
        node.destroy_node()
        rclpy.try_shutdown()
    return code


def _spin(executor):
    try:
        executor.spin()
    except (ExternalShutdownException, rclpy.executors.ShutdownException):
        pass


if __name__ == '__main__':
    sys.exit(main())
