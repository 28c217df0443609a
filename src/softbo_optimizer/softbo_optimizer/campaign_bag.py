"""What a campaign's bag holds, for resume, offline replay and reports (plain Python).

A softbo campaign bag is a rosbag2 MCAP bag with
  - a `softbo/trials` topic of softbo_msgs/msg/TrialRecord, one per trial, each carrying the
    optimiser's state after that trial (optimizer_state_json);
  - the campaign's description in rosbag2's custom_data under `softbo.campaign` (JSON):
    method, seed, the domain, the optimiser options and its state before the first trial,
    so a campaign can be re-run from the start (replay --offline) and checked on resume.

Resume continues the campaign in the same bag directory, in the next file (`<name>_<i>.mcap`,
i = number of files already there): the same naming rosbag2 uses for a split bag, so the
directory stays one bag that `ros2 bag play` plays whole. Trial ids are
`i * 1_000_000 + k` (k = 1, 2, ... within the file), so a resumed campaign never reuses an
id, even one a killed process sent to the driver without recording it.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from typing import Dict, List, Optional

from .bag.reader import BagReader, BagReadError

CAMPAIGN_KEY = 'softbo.campaign'
DESCRIPTION_FORMAT = 1
TRIALS_TOPIC = 'softbo/trials'
IDS_PER_FILE = 1_000_000

TRIAL_FIELDS = (
    'n', 'trial_id', 'method', 'velocity_mm_s', 'acceleration_mm_s2', 't_op_s',
    't_op_measured_s', 't_vib_s', 't_cy_s', 'status', 'reason', 'attempts', 'acquisition_value',
    'theta', 'delta', 'tau_th', 'posterior_mean_s', 'posterior_std_s', 'count_at_setting',
    'best_velocity_mm_s', 'best_acceleration_mm_s2', 'best_mean_t_cy_s', 'done',
    'optimizer_state_json')


class CampaignBagError(RuntimeError):
    """A bag that cannot be used the way asked (foreign, empty, other method/domain...)."""


def trial_id_sequence(file_index: int):
    """Fresh trial ids for the campaign file with this index."""
    base = int(file_index) * IDS_PER_FILE
    k = 0
    while True:
        k += 1
        if k >= IDS_PER_FILE:
            raise RuntimeError('more than a million RunTrial calls in one bag file')
        yield base + k


def describe(method: str, seed, options: dict, initial_state: dict) -> str:
    return json.dumps({'format': DESCRIPTION_FORMAT, 'method': method, 'seed': seed,
                       'domain': initial_state.get('domain'), 'options': options,
                       'initial_state': initial_state},
                      allow_nan=True, separators=(',', ':'), sort_keys=True)


def _topic_key(name: str) -> str:
    return name.lstrip('/')


@dataclass
class CampaignBag:
    reader: BagReader
    description: dict
    trials: List[dict] = field(default_factory=list)    # TrialRecord fields, in order

    @property
    def method(self) -> str:
        return self.description['method']

    @property
    def domain(self) -> dict:
        return self.description['domain']

    @property
    def last_state(self) -> dict:
        if not self.trials:
            return self.description['initial_state']
        return json.loads(self.trials[-1]['optimizer_state_json'])

    def topic_name(self, relative: str) -> Optional[str]:
        """The recorded (absolute) name of a topic given relative, e.g. 'softbo/energy'."""
        for name in self.reader.topics():
            if _topic_key(name) == _topic_key(relative) or name.endswith('/' + relative):
                return name
        return None


def read_campaign_bag(path: str) -> CampaignBag:
    """Open a bag and check it is a softbo campaign; raise CampaignBagError saying why not."""
    try:
        reader = BagReader(path)
    except BagReadError as error:
        raise CampaignBagError(str(error)) from error
    raw = reader.custom_data().get(CAMPAIGN_KEY)
    if raw is None:
        raise CampaignBagError(
            f'{path} is a ROS 2 bag but not a softbo campaign (no {CAMPAIGN_KEY!r} in its '
            'custom_data); record one with the optimize node')
    try:
        description = json.loads(raw)
        if description.get('format') != DESCRIPTION_FORMAT:
            raise ValueError(f"description format {description.get('format')!r}")
        for key in ('method', 'domain', 'initial_state'):
            description[key]  # noqa: B018 (presence check)
    except (ValueError, KeyError, TypeError, AttributeError) as error:
        raise CampaignBagError(f'{path}: unreadable campaign description ({error})') from error
    bag = CampaignBag(reader=reader, description=description)
    topic = bag.topic_name(TRIALS_TOPIC)
    if topic is not None:
        for message, decoded in reader.decoded([topic]):
            bag.trials.append({name: getattr(decoded, name) for name in TRIAL_FIELDS})
            bag.trials[-1]['log_time_ns'] = message.log_time_ns
    return bag


def check_resumable(bag: CampaignBag, method: str, domain: dict, path: str):
    """The configured campaign must be the recorded one; say exactly what differs."""
    if bag.method != method:
        raise CampaignBagError(
            f'cannot resume {path}: it is a campaign of method {bag.method!r}, but this run is '
            f'configured for {method!r} (set method: {bag.method}, or start a new bag)')
    if not _same_domain(bag.domain, domain):
        raise CampaignBagError(
            f'cannot resume {path}: its domain {_domain_text(bag.domain)} differs from the '
            f'configured domain {_domain_text(domain)} (resume with the recorded domain, or '
            'start a new bag)')
    ns = [t['n'] for t in bag.trials]
    if ns != list(range(1, len(ns) + 1)):
        raise CampaignBagError(f'cannot resume {path}: its trial records are not numbered '
                               f'1..{len(ns)} in order (found {ns[:10]}...)')
    if bag.trials and bag.trials[-1]['done']:
        raise CampaignBagError(
            f'cannot resume {path}: the campaign already finished (its stopping rule fired '
            f'after trial {bag.trials[-1]["n"]})')


def _same_domain(a: dict, b: dict) -> bool:
    try:
        return (a.get('scaling', 'unit') == b.get('scaling', 'unit')
                and _close(a['velocity_mm_s'], b['velocity_mm_s'])
                and _close(a['acceleration_mm_s2'], b['acceleration_mm_s2']))
    except (KeyError, TypeError, AttributeError):
        return False


def _close(x, y) -> bool:
    return len(x) == len(y) and all(math.isclose(float(p), float(q), abs_tol=1e-9)
                                    for p, q in zip(x, y))


def _domain_text(d: dict) -> str:
    try:
        v, a = d['velocity_mm_s'], d['acceleration_mm_s2']
        return (f'(v {min(v):g}..{max(v):g} mm/s x{len(v)}, a {min(a):g}..{max(a):g} mm/s^2 '
                f'x{len(a)}, scaling {d.get("scaling", "unit")})')
    except (KeyError, TypeError, ValueError):
        return repr(d)


def trials_by_topic(bag: CampaignBag) -> Dict[str, int]:
    return {name: t.message_count for name, t in bag.reader.topics().items()}
