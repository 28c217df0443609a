"""Before each trial: wait until the bag will hear the trial's traces.

The driver arms the camera before any motion (ArmCamera), so the camera is ready for the
trial; nothing made the optimiser's own recording subscriptions (motion events, energy,
Settled) ready for it. A subscription that matches its publisher late loses what was sent
before (volatile QoS): on a fresh start the bag once missed 69 of trial 1's 182 energy frames.
The trial's t_vib and t_cy come in the RunTrial answer and are not affected; its evidence in
the bag is.

So before each attempt the campaign waits, at most `recording_wait_s`, until every recorded
topic has a matched publisher and every compatible publisher in the graph is matched. A topic
still missing at the deadline is named once, and later trials do not wait for it again until it
has been matched (a campaign against a driver whose camera is down is not slowed down on every
pause poll). No rclpy here: `sources()` is the recorder's graph query.
"""

from __future__ import annotations

import time
from typing import Callable, Dict, Iterable

ABSENT = 'no publisher'  # nothing in the graph publishes it (yet)
UNMATCHED = 'not matched yet'  # publishers in the graph this subscription has not matched
POLL_S = 0.05


class StoppedWaiting(Exception):
    """A stop signal came while waiting; no trial was started."""


class RecordingGate:
    """sources() -> {topic: ABSENT | UNMATCHED} for the topics not ready (ready ones left out).

    wait_s() -> the live limit, s. sleep(s) -> True when a stop arrived (Event.wait).
    warn(text) says which traces a trial may lack.
    """

    def __init__(
        self,
        sources: Callable[[], Dict[str, str]],
        wait_s: Callable[[], float],
        sleep: Callable[[float], bool],
        warn: Callable[[str], None],
        clock: Callable[[], float] = time.monotonic,
    ):
        self._sources = sources
        self._wait_s = wait_s
        self._sleep = sleep
        self._warn = warn
        self._clock = clock
        self._given_up = set()

    def wait(self) -> Dict[str, str]:
        """Return when ready or at the deadline; what is still missing then."""
        deadline = self._clock() + self._wait_s()
        while True:
            missing = self._sources()
            # once matched, a topic given up on is waited for again should it go missing
            self._given_up &= set(missing)
            pending = {t: why for t, why in missing.items() if t not in self._given_up}
            if not pending:
                return missing
            if self._clock() >= deadline:
                self._given_up |= set(pending)
                self._warn(describe(pending, self._wait_s()))
                return missing
            if self._sleep(POLL_S):
                raise StoppedWaiting('stopped on request before the trial started')


def describe(pending: Dict[str, str], waited_s: float) -> str:
    parts = ', '.join(f'{topic} ({why})' for topic, why in sorted(pending.items()))
    return (
        f'recording: after {waited_s:g} s, {parts}; the trial goes on, but the bag may lack '
        "its traces there (its t_vib and t_cy come in the driver's answer). Later trials "
        'do not wait for these topics again until their publishers match'
    )


def not_ready(
    topics: Iterable[str],
    matched_count: Callable[[str], int],
    compatible_publishers: Callable[[str], int],
) -> Dict[str, str]:
    """{topic: ABSENT | UNMATCHED} from the two counts the graph gives for each topic."""
    missing = {}
    for topic in topics:
        matched, known = matched_count(topic), compatible_publishers(topic)
        if matched == 0 and known == 0:
            missing[topic] = ABSENT
        elif matched < max(known, 1):
            missing[topic] = UNMATCHED
    return missing
