"""A live campaign as a plain-Python loop: ask -> run the trial -> tell -> record.

The loop knows nothing about ROS: `run_trial(trial_id, setting)` runs one trial (the optimize
node passes a RunTrial service call; tests pass a function) and `record(outcome)` stores the
result (the node writes it to the bag and publishes it). The record is complete before the
next trial is asked for, which is what makes a killed campaign resumable from its last record.

Outcomes (outcome.py): the loop switches on RunTrial's `status`. OK is told to the
optimiser as t_cy. A failed attempt (settle timeout, invalid measurement, aborted, internal)
is retried up to `retries` more times, each call with a fresh trial id (ids are never reused);
if every attempt fails the optimiser is told the trial failed and the record says
RecordStatus.FAILED with the last reason. REJECTED (the driver's validation refused the setting,
nothing moved) is not retried: the same request would be refused again; it is told as failed
and recorded as RecordStatus.REJECTED. Nothing is dropped; every record keeps the last attempt's
RunTrial status.

Pauses: BUSY, NOT_READY and PROTECTIVE_STOP are no attempt at all: the campaign announces a
pause, asks again every `pause_poll_s` with a fresh trial id, and goes on when the driver accepts
(after `max_pause_s`, if set, the refusals count as failed attempts again).

Stopping: the optimiser's own rule (`done`), a cap on trials (counting failed ones), a cap on
campaign time, or a stop request (Ctrl-C), checked between trials only: a trial that has
started is always finished and recorded.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import KW_ONLY, dataclass
from typing import Callable, Dict, Iterator, List, Optional

from softbo_common.parameters import LIVE, Spec, coerce
from softbo_common.status import RecordStatus, RunTrialStatus

from .outcome import NAN, RunTrialAnswer, TrialRecordData, checked, finite_or_nan
from .result import CampaignResult, campaign_result

#: How far the optimiser's known motion time may be from the driver's before it is said (s).
MOTION_TIME_TOLERANCE_S = 0.005


class AbortCampaign(Exception):
    """Raised by run_trial to end the campaign at once, the trial in progress unrecorded
    (a second Ctrl-C, a driver that went away). The bag then ends at the previous trial."""


# The numbers the loop runs by, and what each may be; `update()` changes them between trials
# (the node declares them as its live parameters and applies `ros2 param set` through it).
LIMITS: Dict[str, Spec] = {
    'max_trials': Spec(
        0,
        'stop after this many trials, failed ones included, counted over the whole campaign '
        '(0 = no cap); live',
        lo=0,
        when=LIVE,
    ),
    'max_time_s': Spec(
        0.0,
        'stop starting trials after this long, s (0 = no cap); live',
        lo=0.0,
        when=LIVE,
        unit='s',
    ),
    'retries': Spec(
        2,
        'extra RunTrial calls for a failed trial, each with a fresh trial id, before it is told '
        'as failed; live',
        lo=0,
        hi=100,
        when=LIVE,
    ),
    'retry_delay_s': Spec(
        2.0, 'wait before retrying a failed attempt, s; live', lo=0.0, when=LIVE, unit='s'
    ),
    'pause_poll_s': Spec(
        2.0,
        'while the driver is busy or the robot not ready, ask again this often, s; such refusals '
        'use up no retry; live',
        lo=0.0,
        lo_open=True,
        when=LIVE,
        unit='s',
    ),
    'max_pause_s': Spec(
        0.0,
        'after this long paused, refusals count as failed attempts again, s (0 = wait as long as '
        'it takes); live',
        lo=0.0,
        when=LIVE,
        unit='s',
    ),
}


def check_limit(name: str, value):
    """The value in its type; ValueError naming the setting and what is allowed otherwise."""
    return coerce(name, value, LIMITS[name])


@dataclass(eq=False)
class Campaign:
    """Runs trials until a stopping rule fires; see the module docstring. The LIMITS given are
    checked as `update()` checks them; n is the index of the last recorded trial."""

    optimizer: object
    run_trial: Callable[[int, object], RunTrialAnswer]
    record: Callable[[TrialRecordData], None]
    _: KW_ONLY
    method: str
    trial_ids: Iterator[int]
    first_n: int = 1
    max_trials: int = 0
    max_time_s: float = 0.0
    retries: int = 2
    retry_delay_s: float = 0.0
    sleep: Callable[[float], object] = time.sleep
    should_stop: Callable[[], bool] = lambda: False
    on_failed_attempt: Optional[Callable[[int, int, int, RunTrialAnswer], None]] = None
    clock: Callable[[], float] = time.monotonic
    wall_clock_ns: Callable[[], int] = time.time_ns
    pause_poll_s: float = 2.0
    max_pause_s: float = 0.0
    on_pause: Optional[Callable[[int, RunTrialAnswer], None]] = None
    on_resume: Optional[Callable[[int, float], None]] = None
    on_motion_time_mismatch: Optional[Callable[[int, object, float, float], None]] = None
    campaign_id: str = ''

    def __post_init__(self):
        self.n = self.first_n - 1
        self.update(**{name: getattr(self, name) for name in LIMITS})
        self._motion_time_checked = False
        self.started = self.clock()
        self.stop_reason: Optional[str] = None
        self.outcomes: List[TrialRecordData] = []

    def _check_motion_time(self, n, setting, t_op_s):
        """Once, at the first trial with a motion time: does the optimiser's known one match?

        An optimiser that takes the motion time as known (nbo, from its path options) and a
        driver whose path is another compute different t_op: its prior is then off (it still
        learns, more slowly). Said once; the trials are told as they are.
        """
        known = getattr(self.optimizer, 'motion_time_s', None)
        if self._motion_time_checked or known is None or not math.isfinite(t_op_s):
            return
        self._motion_time_checked = True
        model_s = known(setting)
        if (
            model_s is not None
            and abs(model_s - t_op_s) > MOTION_TIME_TOLERANCE_S
            and self.on_motion_time_mismatch is not None
        ):
            self.on_motion_time_mismatch(n, setting, model_s, float(t_op_s))

    def update(self, **settings):
        """Change the caps, retries and pause settings; all checked before any is applied."""
        for name in settings:
            if name not in LIMITS:
                raise ValueError(f'{name} is not a campaign setting ({", ".join(LIMITS)})')
        values = {name: check_limit(name, value) for name, value in settings.items()}
        for name, value in values.items():
            setattr(self, name, value)

    # ------------------------------------------------------------------ stopping
    def _check_stop(self) -> Optional[str]:
        if self.optimizer.done:
            return f'optimiser stopped ({getattr(self.optimizer, "stop_reason", None) or "done"})'
        if self.max_trials and self.n >= self.max_trials:
            return f'trial cap reached (max_trials = {self.max_trials})'
        if self.max_time_s and self.clock() - self.started >= self.max_time_s:
            return f'campaign time cap reached (max_time_s = {self.max_time_s:g} s)'
        if self.should_stop():
            return 'stopped on request'
        return None

    # ------------------------------------------------------------------ one trial
    def _attempt(self, trial_id, setting) -> RunTrialAnswer:
        try:
            return checked(self.run_trial(trial_id, setting))
        except AbortCampaign:
            self.stop_reason = 'aborted'
            raise
        except Exception as error:  # a transport failure is a failed attempt, not a crash
            return RunTrialAnswer(
                RunTrialStatus.INTERNAL, f'{type(error).__name__}: {error}', moved=True
            )

    def step(self) -> Optional[TrialRecordData]:
        """Run and record one trial; None (and stop_reason set) when a rule says stop."""
        self.stop_reason = self._check_stop()
        if self.stop_reason:
            return None
        opt = self.optimizer
        setting = opt.ask()
        decision = dict(getattr(opt, 'last_decision', {}) or {})
        n = self.n + 1
        attempts, ids = 0, []
        paused_since = None
        result = RunTrialAnswer(RunTrialStatus.INTERNAL, 'not run')
        while attempts <= self.retries:
            if attempts and self.retry_delay_s:
                self.sleep(self.retry_delay_s)
            trial_id = next(self.trial_ids)
            ids.append(trial_id)
            attempts += 1
            asked_at = self.clock()
            result = self._attempt(trial_id, setting)
            if result.is_pause and not (
                self.max_pause_s
                and paused_since is not None
                and self.clock() - paused_since > self.max_pause_s
            ):
                # The robot needs a person (a protective stop) or the driver is still busy
                # with a trial of an earlier run: this is no attempt. Wait and ask again.
                attempts -= 1
                if paused_since is None:
                    paused_since = self.clock()
                    if self.on_pause is not None:
                        self.on_pause(n, result)
                if self.should_stop():
                    self.stop_reason = f'stopped on request while paused ({result.message})'
                    return None
                self.sleep(self.pause_poll_s)
                continue
            if paused_since is not None and not result.is_pause:
                # The pause ended when the driver took this request, not when it answered.
                if self.on_resume is not None:
                    self.on_resume(n, max(0.0, asked_at - paused_since))
                paused_since = None
            if result.success or result.rejected:
                break
            if self.on_failed_attempt is not None:
                # (n, attempt, trial id, result): the reasons of retried attempts are logged,
                # the record keeps the last one.
                self.on_failed_attempt(n, attempts, trial_id, result)
            if self.should_stop():
                # Ctrl-C reaches every node at once under ros2 launch: the driver aborts the
                # trial in progress ("shutdown") while this loop is stopping. No retry then;
                # the aborted trial is recorded with its reason, never dropped.
                break
        ringing = (
            finite_or_nan(result.ringing_frequency_hz),
            finite_or_nan(result.ringing_damping_ratio),
        )
        if hasattr(opt, 'note_ringing'):  # the extended space tunes its shaper to it
            opt.note_ringing(*ringing)
        if result.success:
            opt.tell(setting, float(result.t_cy_s))
            self._check_motion_time(n, setting, result.t_op_s)
            status, reason = RecordStatus.OK, ''
        else:
            status = RecordStatus.REJECTED if result.rejected else RecordStatus.FAILED
            reason = result.message or 'failed without a reason'
            opt.tell_failed(setting, reason)
        done = bool(opt.done)  # may decide the next setting; the state below then holds it
        state_json = json.dumps(opt.state_dict(), allow_nan=True, separators=(',', ':'))
        best = opt.best()
        delta = decision.get('delta')
        outcome = TrialRecordData(
            n=n,
            trial_id=ids[-1],
            method=self.method,
            campaign_id=self.campaign_id,
            velocity_mm_s=float(setting[0]),
            acceleration_mm_s2=float(setting[1]),
            t_op_s=finite_or_nan(result.t_op_s),
            t_op_measured_s=finite_or_nan(result.t_op_measured_s),
            t_vib_s=finite_or_nan(result.t_vib_s) if result.success else NAN,
            t_cy_s=finite_or_nan(result.t_cy_s) if result.success else NAN,
            status=status,
            reason=reason,
            attempts=attempts,
            run_trial_status=int(result.status),
            acquisition_value=finite_or_nan(decision.get('acquisition_value')),
            theta=finite_or_nan(decision.get('theta')),
            delta=bool(delta) if delta is not None else False,
            tau_th=finite_or_nan(decision.get('tau_th')),
            posterior_mean_s=finite_or_nan(decision.get('posterior_mean_s')),
            posterior_std_s=finite_or_nan(decision.get('posterior_std_s')),
            count_at_setting=opt.count_at(setting),
            best_velocity_mm_s=float(best.setting[0]) if best else NAN,
            best_acceleration_mm_s2=float(best.setting[1]) if best else NAN,
            best_mean_t_cy_s=float(best.mean_s) if best else NAN,
            done=done,
            optimizer_state_json=state_json,
            stamp_ns=int(self.wall_clock_ns()),
            trial_ids=ids,
            motion=getattr(setting, 'motion', ''),
            ringing_frequency_hz=ringing[0],
            ringing_damping_ratio=ringing[1],
        )
        self.record(outcome)  # on disk before the next trial is asked for
        self.n = n
        self.outcomes.append(outcome)
        return outcome

    def run(self) -> CampaignResult:
        while self.step() is not None:
            pass
        return self.result()

    # ------------------------------------------------------------------ the result
    def result(self) -> CampaignResult:
        return campaign_result(
            self.optimizer, self.method, self.stop_reason or 'not finished', trials=self.n
        )
