"""The camera or the driver dies mid-trial (SIGKILL) on the simulated lab run by `bringup`,
which restarts it: the trial is retried, the campaign reaches its cap, nothing recorded is
lost, and when bringup exits no process of the run is left."""

import os
import re

import pytest
from fault_graph import (
    PHASE_ABORTED,
    PHASE_ARRIVED,
    PHASE_STARTED,
    MotionWatch,
    assert_records_are_the_printed_lines,
    check_bag_dir,
    executable,
    kill_group_of,
    pids_with,
    progress,
    records,
    sim_params,
    wait_until,
)

pytestmark = pytest.mark.slow

MAX_TRIALS = 4
VICTIM_TRIAL = 2  # n of the trial killed right after its ARRIVED (its first attempt)


@pytest.fixture
def watch(ros_context):
    w = MotionWatch(ros_context)
    yield w
    w.close()


def _run_bringup_and_kill(tmp_path, spawn, watch, victim):
    params = sim_params(tmp_path / 'params.yaml')
    bringup = spawn(
        [
            executable('softbo_bringup', 'bringup'),
            '--params',
            params,
            '--runs',
            str(tmp_path / 'runs'),
            '--max-trials',
            str(MAX_TRIALS),
            '--no-report',
        ],
        name='bringup',
        cwd=str(tmp_path),
    )

    # the node's process: its command line names it and this test's parameter file (found
    # during the motion, so that the kill follows the ARRIVED at once: the camera settles a
    # short ringing in a fraction of a second)
    def victims():
        return [p for p in pids_with(f'__node:={victim}') if p in pids_with(params)]

    victim_id = watch.wait_for_trial(VICTIM_TRIAL, PHASE_STARTED, 60)
    assert victim_id, bringup.output()
    pids = victims()  # during the motion
    assert pids and watch.wait_for(victim_id, PHASE_ARRIVED, 30), bringup.output()
    for pid in pids:
        kill_group_of(pid)
    assert bringup.wait(80) == 0, bringup.output()
    out = bringup.output()
    run_dir = re.search(r'campaign folder: (\S+)', out).group(1)
    return out, run_dir, params, victim_id


def _check_campaign(out, run_dir, params, victim, victim_id, status):
    assert f'{victim} exited with code -9: restarting it' in out, out
    lines = progress(out)
    bag = os.path.join(run_dir, 'bag')
    recs = records(bag)
    # everything printed is in the bag, and the campaign went on to its cap
    assert_records_are_the_printed_lines(recs, lines)
    assert [r.n for r in recs] == list(range(1, MAX_TRIALS + 1)), out
    hit = recs[VICTIM_TRIAL - 1]
    # the killed trial was retried with a fresh id (or, at worst, recorded FAILED with why)
    assert hit.attempts >= 2 or (hit.status == 1 and hit.reason), hit
    # the record carries the last attempt's id: a fresh one, never the killed trial's
    assert hit.trial_id != victim_id and hit.trial_id not in [
        r.trial_id for r in recs if r is not hit
    ]
    assert len({r.campaign_id for r in recs}) == 1 and recs[0].campaign_id
    # the lost attempt, with the status the optimiser switched on
    assert re.search(
        rf'attempt 1 of trial n={VICTIM_TRIAL} \(id {victim_id}\) failed: .*'
        rf'\(status {status}\)',
        out,
    ), out
    assert all(r.status == 0 for i, r in enumerate(recs) if i != VICTIM_TRIAL - 1), out
    # the bag is whole (footer, summary) and holds every trial's events
    messages, _info = check_bag_dir(bag)
    assert [r.n for r in messages['/softbo/trials']] == list(range(1, MAX_TRIALS + 1))
    # bringup left nothing behind: no process names this run's files any more
    assert wait_until(lambda: not pids_with(params) and not pids_with(run_dir), 5), (
        pids_with(params),
        pids_with(run_dir),
    )
    return recs, messages


def test_camera_killed_mid_trial_is_restarted_and_the_campaign_completes(tmp_path, spawn, watch):
    out, run_dir, params, victim_id = _run_bringup_and_kill(tmp_path, spawn, watch, 'camera')
    recs, messages = _check_campaign(out, run_dir, params, 'camera', victim_id, 'SETTLE_TIMEOUT')
    # the driver waited settle_wait_timeout_s for the dead camera, then disarmed the trial
    aborted = [
        e
        for e in messages['/softbo/motion_event']
        if e.trial_id == victim_id and e.phase == PHASE_ABORTED
    ]
    assert aborted and 'settle_wait_timeout_s' in aborted[0].reason, aborted


def test_driver_killed_mid_trial_comes_back_and_the_campaign_completes(tmp_path, spawn, watch):
    out, run_dir, params, victim_id = _run_bringup_and_kill(tmp_path, spawn, watch, 'driver')
    # the optimiser's own answer for a lost driver: ABORTED (the robot may have moved)
    recs, _messages = _check_campaign(out, run_dir, params, 'driver', victim_id, 'ABORTED')
    # it noticed the driver's loss instead of waiting out trial_timeout_s
    assert re.search(
        r"(driver node \S+ restarted|driver's RunTrial server went away) during "
        rf'trial {victim_id}: its answer is lost',
        out,
    ), out
    assert recs[VICTIM_TRIAL - 1].status == 0, out
    # the new driver's simulated clock starts at 0 s again: the camera forgot the old clock's
    # frames instead of measuring the new trials on them
    with open(os.path.join(run_dir, 'logs', 'camera.log')) as f:
        camera_log = f.read()
    assert 'the image source restarted; frames of its old clock are forgotten' in camera_log
    for r in recs:
        if r.n > VICTIM_TRIAL:
            assert r.attempts == 1 and r.status == 0, r
