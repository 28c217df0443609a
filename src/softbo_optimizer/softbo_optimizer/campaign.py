"""A live campaign as a plain-Python loop: ask -> run the trial -> tell -> record.

The loop knows nothing about ROS: `run_trial(trial_id, setting)` runs one trial (the optimize
node passes a RunTrial service call; tests pass a function) and `record(outcome)` stores the
result (the node writes it to the bag and publishes it). The record is complete before the
next trial is asked for, which is what makes a killed campaign resumable from its last record.

Failures: a trial that fails is retried up to `retries` more times, each call with a fresh
trial id (ids are never reused); if every attempt fails the optimiser is told the trial failed
and the record says STATUS_FAILED with the last reason. A request the driver rejects (its
validation refused the setting, nothing moved) is not retried: the same request would be
refused again. It is told as failed and recorded as STATUS_REJECTED. Nothing is dropped.

Pauses: a refusal that says the robot is not ready ("robot not ready: protective stop") or the
driver is busy ("busy: ...") is no attempt at all (nothing moved): the campaign announces a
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
from dataclasses import asdict, dataclass, field
from typing import Callable, Iterator, List, Optional

STATUS_OK = 0       # TrialRecord.STATUS_OK
STATUS_FAILED = 1   # TrialRecord.STATUS_FAILED
STATUS_REJECTED = 2  # TrialRecord.STATUS_REJECTED

NAN = float('nan')
SECONDS_PER_DAY = 60 * 60 * 24


@dataclass
class TrialResult:
    """What one RunTrial call answered (or why it gave no answer)."""

    success: bool
    message: str = ''
    t_op_s: float = NAN
    t_op_measured_s: float = NAN
    t_vib_s: float = NAN
    t_cy_s: float = NAN
    rejected: bool = False   # the driver refused the request itself; nothing moved


@dataclass
class TrialOutcome:
    """Everything a TrialRecord holds (same field names, plain Python)."""

    n: int
    trial_id: int
    method: str
    velocity_mm_s: float
    acceleration_mm_s2: float
    t_op_s: float = NAN
    t_op_measured_s: float = NAN
    t_vib_s: float = NAN
    t_cy_s: float = NAN
    status: int = STATUS_OK
    reason: str = ''
    attempts: int = 1
    acquisition_value: float = NAN
    theta: float = NAN
    delta: bool = False
    tau_th: float = NAN
    posterior_mean_s: float = NAN
    posterior_std_s: float = NAN
    count_at_setting: int = 0
    best_velocity_mm_s: float = NAN
    best_acceleration_mm_s2: float = NAN
    best_mean_t_cy_s: float = NAN
    done: bool = False
    optimizer_state_json: str = ''
    stamp_ns: int = 0
    trial_ids: List[int] = field(default_factory=list)  # every id this trial used (not in msg)

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass
class CampaignResult:
    method: str
    stop_reason: str
    trials: int                      # trials run in the whole campaign (this session and earlier)
    successful_trials: int
    best_velocity_mm_s: float = NAN
    best_acceleration_mm_s2: float = NAN
    best_mean_t_cy_s: float = NAN
    best_count: int = 0
    cycles_per_day_at_optimum: float = NAN
    flat_out_velocity_mm_s: float = NAN
    flat_out_acceleration_mm_s2: float = NAN
    flat_out_mean_t_cy_s: Optional[float] = None   # None: never measured in this campaign
    flat_out_count: int = 0
    cycles_per_day_flat_out: Optional[float] = None

    def to_dict(self) -> dict:
        return {k: (None if isinstance(v, float) and math.isnan(v) else v)
                for k, v in asdict(self).items()}

    def summary_lines(self) -> List[str]:
        lines = [f'campaign finished: {self.stop_reason}',
                 f'  trials used: {self.trials} ({self.successful_trials} with a cycle time)']
        if math.isfinite(self.best_mean_t_cy_s):
            lines.append(f'  s_opt: v = {self.best_velocity_mm_s:g} mm/s, '
                         f'a = {self.best_acceleration_mm_s2:g} mm/s^2, mean t_cy = '
                         f'{self.best_mean_t_cy_s:.3f} s over {self.best_count} trials')
            lines.append('  cycles per day at s_opt (eq. 32): '
                         f'{self.cycles_per_day_at_optimum:,.0f}')
        else:
            lines.append('  s_opt: none (no trial gave a cycle time)')
        flat = (f'v = {self.flat_out_velocity_mm_s:g} mm/s, '
                f'a = {self.flat_out_acceleration_mm_s2:g} mm/s^2')
        if self.cycles_per_day_flat_out is not None:
            lines.append(f'  cycles per day flat out ({flat}): {self.cycles_per_day_flat_out:,.0f} '
                         f'(mean t_cy {self.flat_out_mean_t_cy_s:.3f} s over '
                         f'{self.flat_out_count} trials)')
        else:
            lines.append(f'  cycles per day flat out ({flat}): unknown (never measured in this '
                         'campaign)')
        return lines


def cycles_per_day(mean_t_cy_s: float) -> float:
    """Paper eq. 32: N_cy = 86400 s / mean t_cy."""
    return SECONDS_PER_DAY / mean_t_cy_s if mean_t_cy_s > 0 else NAN


def _finite_or_nan(x) -> float:
    try:
        x = float(x)
    except (TypeError, ValueError):
        return NAN
    return x


def progress_line(o: TrialOutcome) -> str:
    """The one line printed per trial (tests parse it: keep the key=value layout)."""
    status = {STATUS_OK: 'ok', STATUS_FAILED: 'FAILED', STATUS_REJECTED: 'REJECTED'}[o.status]
    t_cy = f'{o.t_cy_s:.3f}s' if math.isfinite(o.t_cy_s) else 'nan'
    best = (f'best=({o.best_velocity_mm_s:g},{o.best_acceleration_mm_s2:g}) '
            f'mean={o.best_mean_t_cy_s:.3f}s' if math.isfinite(o.best_mean_t_cy_s)
            else 'best=none')
    line = (f'trial n={o.n} id={o.trial_id} v={o.velocity_mm_s:g}mm/s '
            f'a={o.acceleration_mm_s2:g}mm/s^2 t_cy={t_cy} |J(s)|={o.count_at_setting} {best} '
            f'status={status}')
    if o.attempts > 1:
        line += f' attempts={o.attempts}'
    if o.reason:
        line += f' reason="{o.reason}"'
    if o.done:
        line += ' done'
    return line


PAUSE_PREFIXES = ('robot not ready:', 'busy:')


def is_pause(result: 'TrialResult') -> bool:
    """A refusal that means "not now" rather than "this trial failed": the driver says the
    robot is not ready (protective or emergency stop, not running, away from P_S) or that it
    is busy with another trial. Nothing moved; the campaign waits instead of failing trials."""
    if result.success or result.rejected:
        return False
    t_moved = _finite_or_nan(result.t_op_measured_s)
    moved = math.isfinite(t_moved) and t_moved > 0
    return not moved and (result.message or '').lower().startswith(PAUSE_PREFIXES)


class AbortCampaign(Exception):
    """Raised by run_trial to end the campaign at once, the trial in progress unrecorded
    (a second Ctrl-C, a driver that went away). The bag then ends at the previous trial."""


class Campaign:
    """Runs trials until a stopping rule fires; see the module docstring."""

    def __init__(self, optimizer, run_trial: Callable[[int, object], TrialResult],
                 record: Callable[[TrialOutcome], None], *, method: str,
                 trial_ids: Iterator[int], first_n: int = 1, max_trials: int = 0,
                 max_time_s: float = 0.0, retries: int = 2, retry_delay_s: float = 0.0,
                 sleep: Callable[[float], object] = time.sleep,
                 should_stop: Callable[[], bool] = lambda: False,
                 on_failed_attempt: Callable[[int, int, int, 'TrialResult'], None] = None,
                 clock: Callable[[], float] = time.monotonic,
                 wall_clock_ns: Callable[[], int] = time.time_ns,
                 trials_before: int = 0,
                 pause_poll_s: float = 2.0, max_pause_s: float = 0.0,
                 on_pause: Callable[[int, str], None] = None,
                 on_resume: Callable[[int, float], None] = None):
        if retries < 0:
            raise ValueError(f'retries must be >= 0, got {retries}')
        if max_trials < 0:
            raise ValueError(f'max_trials must be >= 0 (0 = no cap), got {max_trials}')
        if not max_time_s >= 0:
            raise ValueError(f'max_time_s must be >= 0 (0 = no cap), got {max_time_s}')
        self.optimizer = optimizer
        self.run_trial = run_trial
        self.record = record
        self.method = method
        self.trial_ids = trial_ids
        self.n = first_n - 1                 # index of the last recorded trial
        self.max_trials = int(max_trials)
        self.max_time_s = float(max_time_s)
        self.retries = int(retries)
        if not retry_delay_s >= 0:
            raise ValueError(f'retry_delay_s must be >= 0, got {retry_delay_s}')
        self.retry_delay_s = float(retry_delay_s)
        if not pause_poll_s > 0:
            raise ValueError(f'pause_poll_s must be > 0, got {pause_poll_s}')
        if not max_pause_s >= 0:
            raise ValueError(f'max_pause_s must be >= 0 (0 = wait as long as it takes), got {max_pause_s}')
        self.pause_poll_s = float(pause_poll_s)
        self.max_pause_s = float(max_pause_s)
        self.on_pause = on_pause
        self.on_resume = on_resume
        self.sleep = sleep
        self.should_stop = should_stop
        self.on_failed_attempt = on_failed_attempt
        self.clock = clock
        self.wall_clock_ns = wall_clock_ns
        self.started = clock()
        self.stop_reason: Optional[str] = None
        self.outcomes: List[TrialOutcome] = []
        self._trials_before = trials_before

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
    def step(self) -> Optional[TrialOutcome]:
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
        result = TrialResult(success=False, message='not run')
        while attempts <= self.retries:
            if attempts and self.retry_delay_s:
                self.sleep(self.retry_delay_s)
            trial_id = next(self.trial_ids)
            ids.append(trial_id)
            attempts += 1
            try:
                result = self.run_trial(trial_id, setting)
            except AbortCampaign:
                self.stop_reason = 'aborted'
                raise
            except Exception as error:  # a transport failure is a failed attempt, not a crash
                result = TrialResult(success=False, message=f'{type(error).__name__}: {error}')
            if result.success and not math.isfinite(_finite_or_nan(result.t_cy_s)):
                result = TrialResult(success=False, message=(
                    f'driver reported success without a finite t_cy ({result.t_cy_s!r})'),
                    t_op_s=result.t_op_s, t_op_measured_s=result.t_op_measured_s)
            if is_pause(result) and not (self.max_pause_s and paused_since is not None
                                         and self.clock() - paused_since > self.max_pause_s):
                # The robot needs a person (a protective stop) or is still busy with a trial
                # of an earlier run: nothing moved, so this is no attempt. Wait and ask again.
                attempts -= 1
                if paused_since is None:
                    paused_since = self.clock()
                    if self.on_pause is not None:
                        self.on_pause(n, result.message)
                if self.should_stop():
                    self.stop_reason = f'stopped on request while paused ({result.message})'
                    return None
                self.sleep(self.pause_poll_s)
                continue
            if paused_since is not None and self.on_resume is not None:
                self.on_resume(n, self.clock() - paused_since)
                paused_since = None
            if result.success or result.rejected:
                break
            if self.on_failed_attempt is not None:
                # (n, attempt, trial id, result): the reasons of retried attempts are logged,
                # the record keeps the last one.
                self.on_failed_attempt(n, attempts, trial_id, result)
        if result.success:
            opt.tell(setting, float(result.t_cy_s))
            status, reason = STATUS_OK, ''
        else:
            status = STATUS_REJECTED if result.rejected else STATUS_FAILED
            reason = result.message or 'failed without a reason'
            opt.tell_failed(setting, reason)
        done = bool(opt.done)   # may decide the next setting; the state below then holds it
        state_json = json.dumps(opt.state_dict(), allow_nan=True, separators=(',', ':'))
        counts = opt.counts()
        index = opt.domain.index_of(setting)
        best = opt.best()
        delta = decision.get('delta')
        outcome = TrialOutcome(
            n=n, trial_id=ids[-1], method=self.method,
            velocity_mm_s=float(setting[0]), acceleration_mm_s2=float(setting[1]),
            t_op_s=_finite_or_nan(result.t_op_s), t_op_measured_s=_finite_or_nan(
                result.t_op_measured_s),
            t_vib_s=_finite_or_nan(result.t_vib_s) if result.success else NAN,
            t_cy_s=_finite_or_nan(result.t_cy_s) if result.success else NAN,
            status=status, reason=reason, attempts=attempts,
            acquisition_value=_finite_or_nan(decision.get('acquisition_value')),
            theta=_finite_or_nan(decision.get('theta')),
            delta=bool(delta) if delta is not None else False,
            tau_th=_finite_or_nan(decision.get('tau_th')),
            posterior_mean_s=_finite_or_nan(decision.get('posterior_mean_s')),
            posterior_std_s=_finite_or_nan(decision.get('posterior_std_s')),
            count_at_setting=int(counts[index]),
            best_velocity_mm_s=float(best.setting[0]) if best else NAN,
            best_acceleration_mm_s2=float(best.setting[1]) if best else NAN,
            best_mean_t_cy_s=float(best.mean_s) if best else NAN,
            done=done, optimizer_state_json=state_json, stamp_ns=int(self.wall_clock_ns()),
            trial_ids=ids)
        self.record(outcome)        # on disk before the next trial is asked for
        self.n = n
        self.outcomes.append(outcome)
        return outcome

    def run(self) -> 'CampaignResult':
        while self.step() is not None:
            pass
        return self.result()

    # ------------------------------------------------------------------ the result
    def result(self) -> CampaignResult:
        return campaign_result(self.optimizer, self.method, self.stop_reason or 'not finished',
                               trials=self.n)


def campaign_result(optimizer, method: str, stop_reason: str, trials: int) -> CampaignResult:
    """s_opt, its mean, and eq. 32 at s_opt and at the flat-out setting (max v, max a)."""
    domain = optimizer.domain
    flat_v = float(max(domain.velocities_mm_s))
    flat_a = float(max(domain.accelerations_mm_s2))
    result = CampaignResult(method=method, stop_reason=stop_reason, trials=int(trials),
                            successful_trials=int(optimizer.n_told),
                            flat_out_velocity_mm_s=flat_v, flat_out_acceleration_mm_s2=flat_a)
    best = optimizer.best()
    if best is not None:
        result.best_velocity_mm_s = float(best.setting[0])
        result.best_acceleration_mm_s2 = float(best.setting[1])
        result.best_mean_t_cy_s = float(best.mean_s)
        result.best_count = int(best.count)
        result.cycles_per_day_at_optimum = cycles_per_day(best.mean_s)
    flat = [t for s, t in optimizer.observations()
            if float(s[0]) == flat_v and float(s[1]) == flat_a]
    if flat:
        result.flat_out_count = len(flat)
        result.flat_out_mean_t_cy_s = sum(flat) / len(flat)
        result.cycles_per_day_flat_out = cycles_per_day(result.flat_out_mean_t_cy_s)
    return result
