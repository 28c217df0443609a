"""The optimiser's RunTrial client: one call per attempt, with its own timeout and cancel.

`run(trial_id, setting)` is the campaign loop's `run_trial`. It waits for the answer in
short steps so that it can give up: on a second stop signal (AbortCampaign, nothing
recorded), when no answer came within trial_timeout_s, or when the driver went away or
restarted (driver_watch.py). A missing answer is STATUS_ABORTED with moved = True (the robot
may have moved; campaign/outcome.py). The answer itself is taken as the driver typed it:
`status`, `moved` and the times; `message` only for people.
"""
from __future__ import annotations

import threading
import time

from softbo_common.interfaces import RUN_TRIAL_SERVICE
from softbo_msgs.srv import RunTrial

from ..campaign.loop import AbortCampaign
from .driver_watch import DriverWatch, restarted
from ..campaign.outcome import RunTrialAnswer
from softbo_common.status import RunTrialStatus

POLL_S = 0.1
GRAPH_CHECK_S = 1.0


class DriverUnavailable(AbortCampaign):
    """The RunTrial service is not there (at start, or it went away)."""


class Aborted(AbortCampaign):
    """A stop signal while waiting: abandon the trial in progress."""


class TrialClient:
    """settings() -> the live values of service_wait_s, trial_timeout_s, driver_lost_s."""

    def __init__(self, node, callback_group, settings, stop_requested: threading.Event,
                 abort_requested: threading.Event):
        self._node = node
        self._settings = settings
        self._stop = stop_requested
        self._abort = abort_requested
        self._watch = DriverWatch(node)
        self.client = node.create_client(RunTrial, RUN_TRIAL_SERVICE,
                                         callback_group=callback_group)

    def wait_for_driver(self, timeout_s: float = None):
        timeout_s = self._settings()['service_wait_s'] if timeout_s is None else timeout_s
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if self._abort.is_set() or self._stop.is_set():
                raise Aborted('stopped while waiting for the driver')
            if self.client.wait_for_service(timeout_sec=0.2):
                return
        raise DriverUnavailable(
            f'the driver\'s service {self.client.srv_name} did not appear within {timeout_s:g} s '
            '(is the driver running, in the same ROS_DOMAIN_ID and namespace?)')

    def run(self, trial_id: int, setting) -> RunTrialAnswer:
        if not self.client.service_is_ready():
            self.wait_for_driver()  # DriverUnavailable ends the campaign
        settings = self._settings()
        request = RunTrial.Request(trial_id=int(trial_id), velocity_mm_s=float(setting[0]),
                                   acceleration_mm_s2=float(setting[1]))
        done = threading.Event()
        drivers_before = self._watch.snapshot()
        future = self.client.call_async(request)
        future.add_done_callback(lambda _f: done.set())
        deadline = time.monotonic() + settings['trial_timeout_s']
        no_server_since = None
        next_check = time.monotonic() + GRAPH_CHECK_S
        while not done.wait(POLL_S):
            if self._abort.is_set():
                self._forget(future)
                raise Aborted('stopped twice: trial in progress abandoned')
            now = time.monotonic()
            if now > deadline:
                self._forget(future)
                return RunTrialAnswer(RunTrialStatus.ABORTED, 'no RunTrial answer within trial_timeout_s = '
                                   f'{settings["trial_timeout_s"]:g} s', moved=True)
            if now < next_check:
                continue
            next_check = now + GRAPH_CHECK_S
            if self.client.service_is_ready():
                no_server_since = None
            else:
                no_server_since = no_server_since or now
            who = restarted(drivers_before, self._watch.snapshot())
            if who or (no_server_since and now - no_server_since >= settings['driver_lost_s']):
                self._forget(future)
                what = (f'the driver node {who} restarted' if who
                        else 'the driver\'s RunTrial server went away')
                return RunTrialAnswer(RunTrialStatus.ABORTED, f'{what} during trial {trial_id}: its answer is '
                                   'lost', moved=True)
        response = future.result()
        if response is None:
            return RunTrialAnswer(RunTrialStatus.INTERNAL, 'RunTrial call failed (no response)', moved=True)
        return from_response(response)

    def _forget(self, future):
        future.cancel()
        # rclpy keeps pending requests until their answer; an answer that will never be read
        # must not be taken for the next request's.
        try:
            self.client.remove_pending_request(future)
        except Exception:
            pass


def from_response(response) -> RunTrialAnswer:
    """The typed answer; an answer that contradicts itself is not taken as a success."""
    status = int(response.status)
    message = response.message
    if (status == RunTrialStatus.OK) != bool(response.success):
        message = (f'the driver answered status {status} with success={response.success} '
                   f'(a driver older than the status contract?): {message}')
        status = RunTrialStatus.INTERNAL
    return RunTrialAnswer(status, message, t_op_s=response.t_op_s,
                       t_op_measured_s=response.t_op_measured_s, t_vib_s=response.t_vib_s,
                       t_cy_s=response.t_cy_s, moved=bool(response.moved))
