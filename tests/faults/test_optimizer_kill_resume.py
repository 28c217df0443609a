"""The optimiser is killed -9 mid-trial on the simulated lab (driver and camera keep running)
and restarted on its bag: the campaign resumes, no completed trial is lost, the driver's
STATUS_BUSY with the orphaned trial pauses it (no failed attempt), no trial id is used twice,
and the decisions after the resume are those of an uninterrupted run given the recorded
results (`replay --offline`)."""

import os
import re
import signal

import pytest
from fault_graph import (
    PHASE_ARRIVED,
    MotionWatch,
    assert_records_are_the_printed_lines,
    check_bag_dir,
    executable,
    node_args,
    optimize_params,
    progress,
    records,
    sim_params,
    start_sim_lab,
)

pytestmark = pytest.mark.slow

MAX_TRIALS = 4
KILLED_IN = 2  # n of the trial in progress when the optimiser is killed


def test_optimizer_killed_9_resumes_on_its_bag_with_the_same_decisions(
    tmp_path, spawn, ros_context
):
    # Real time (real_time_factor 1) and a 3 s hold at P_S: the orphaned trial keeps the
    # driver busy for a few seconds after the kill, long enough for the resumed optimiser
    # to meet it.
    params = sim_params(
        tmp_path / 'params.yaml',
        driver={
            'mujoco.real_time_factor': 1.0,
            'home_settle_s': 3.0,
            'settle_wait_timeout_s': 40.0,
        },
    )
    bag = str(tmp_path / 'campaign')
    first = optimize_params(tmp_path / 'first.yaml', bag_path=bag, max_trials=MAX_TRIALS, seed=5)
    again = optimize_params(tmp_path / 'again.yaml', resume_bag=bag, max_trials=MAX_TRIALS, seed=5)
    watch = MotionWatch(ros_context)
    try:
        camera, driver = start_sim_lab(spawn, params)
        assert watch.matched(), 'the watch never matched the driver'
        opt = spawn(
            node_args('softbo_optimizer', 'optimize', 'optimize', params, first), name='optimize'
        )
        orphan_id = watch.wait_for_trial(KILLED_IN, PHASE_ARRIVED, 90)
        assert orphan_id, opt.output() + driver.output()
        opt.signal_group(signal.SIGKILL)
        opt.wait(10)
        printed = progress(opt.output())
        assert len(printed) == KILLED_IN - 1, opt.output()
        # every trial it printed (printing comes after the fsync) is in the bag already
        assert_records_are_the_printed_lines(records(bag), printed)

        resumed = spawn(
            node_args('softbo_optimizer', 'optimize', 'optimize', params, again), name='resumed'
        )
        assert resumed.wait(120) == 0, resumed.output() + driver.output()[-3000:]
    finally:
        watch.close()
    out = resumed.output()
    # no exception in any thread (a recorder that met the orphan's energy before it knew the
    # topic killed the resumed node's spin thread: its RunTrial answers were never read)
    assert 'Traceback' not in out, out
    assert f'resuming after trial {KILLED_IN - 1}' in out, out
    continued = progress(out)
    assert [p['n'] for p in continued] == list(range(KILLED_IN, MAX_TRIALS + 1)), out
    # The orphaned trial made the driver answer STATUS_BUSY (seed 5: for about 26 s of its
    # settle, return and hold, while the resumed optimiser needs a few s to start): that paused
    # the campaign, it cost no attempt.
    assert re.search(
        rf'campaign paused before trial n={KILLED_IN}: .*Waiting for it to finish '
        r'that trial; .*\(status BUSY\)\.',
        out,
    ), out
    assert f'campaign resumed: the driver accepted trial n={KILLED_IN}' in out, out
    recs = records(bag)
    assert_records_are_the_printed_lines(recs, printed + continued)
    assert all(r.status == 0 and r.attempts == 1 for r in recs), out
    # one campaign across the resume, and no trial id used twice: not the orphan's, not one of
    # the first process's
    ids = [r.trial_id for r in recs]
    assert len({r.campaign_id for r in recs}) == 1 and recs[0].campaign_id, recs
    assert len(set(ids)) == len(ids) and orphan_id not in ids, (orphan_id, ids)
    assert orphan_id in watch.started_ids() and len(set(watch.started_ids())) == MAX_TRIALS + 1
    messages, _info = check_bag_dir(bag)  # every file closed, the cut one completed
    assert [r.n for r in messages['/softbo/trials']] == list(range(1, MAX_TRIALS + 1))
    # the resumed run decides as the uninterrupted one would, given the recorded results
    rep = spawn([executable('softbo_optimizer', 'replay'), bag, '--offline'], name='replay')
    assert rep.wait(60) == 0, rep.output()
    assert f'reproducible: all {MAX_TRIALS} decisions' in rep.output(), rep.output()
    for proc in (camera, driver):
        assert proc.proc.poll() is None and 'Traceback' not in proc.output(), proc.output()
    assert os.path.isfile(os.path.join(bag, 'campaign_1.mcap'))
