"""A protective stop mid-campaign (urscript backend on the fake UR controller, a stand-in
Settled publisher since the fake renders no images): the trial in progress is aborted with
that reason, the campaign pauses with a clear message (nothing recorded, nothing sent, no
retry used up while paused) and goes on to its cap once the stop is cleared."""

import re
import time

import pytest
from fault_graph import (
    PHASE_ABORTED,
    PHASE_STARTED,
    MotionWatch,
    assert_records_are_the_printed_lines,
    check_bag_dir,
    node_args,
    progress,
    records,
    robot_campaign_params,
    start_robot_graph,
    wait_until,
)

pytestmark = pytest.mark.slow

MAX_TRIALS = 3
STOPPED_IN = 2  # n of the trial whose motion the protective stop cuts


def test_protective_stop_aborts_the_trial_pauses_the_campaign_and_clear_resumes_it(
    tmp_path, spawn, python_exe, ros_context, free_port
):
    # a 250 mm U-path at 100-200 mm/s: each motion takes 1.5-3 s, time to stop it midway
    fake, driver = start_robot_graph(spawn, python_exe, free_port, 0.7)
    bag = str(tmp_path / 'campaign')
    params = robot_campaign_params(tmp_path / 'optimize.yaml', bag, MAX_TRIALS, 100.0, 200.0)
    watch = MotionWatch(ros_context)
    assert watch.matched(), 'the watch never matched the driver'
    try:
        opt = spawn(node_args('softbo_optimizer', 'optimize', 'optimize', params), name='optimize')
        stopped_id = watch.wait_for_trial(STOPPED_IN, PHASE_STARTED, 60)
        assert stopped_id, opt.output() + driver.output()
        time.sleep(0.3)  # into the motion (1.5-3 s long), not a wait for discovery
        fake.cmd('protective_stop')
        assert watch.wait_for(stopped_id, PHASE_ABORTED, 10), driver.output()
        assert opt.wait_for_output('campaign paused before trial', 20), opt.output()
        # paused: nothing recorded, nothing sent to the robot, for as long as the stop holds
        programs = len(fake.programs())
        lines = len(progress(opt.output()))
        time.sleep(2.0)  # 4 of the optimiser's pause polls (pause_poll_s 0.5)
        assert len(fake.programs()) == programs, fake.programs()[programs:]
        assert len(progress(opt.output())) == lines == STOPPED_IN - 1, opt.output()
        assert opt.proc.poll() is None
        fake.cmd('clear')
        assert opt.wait(60) == 0, opt.output() + driver.output()[-3000:]
    finally:
        watch.close()
    out = opt.output()
    aborted = [e for e in watch.events if e[1] == PHASE_ABORTED]
    assert aborted == [(stopped_id, PHASE_ABORTED, 'protective stop')], watch.events
    # the stop cut a motion short (moved): a failed attempt, retried with a fresh id ...
    assert re.search(
        rf'attempt 1 of trial n={STOPPED_IN} \(id {stopped_id}\) failed: .*'
        r'retrying in .*\(status PROTECTIVE_STOP\)',
        out,
    ), out
    # ... which the stop refuses before anything moves: a pause
    assert re.search(
        rf'campaign paused before trial n={STOPPED_IN}: .*protective stop.*Nothing '
        r'moved\. (Clear it at the robot|Fix what it names \(the robot).*'
        r'\(status (NOT_READY|PROTECTIVE_STOP)\)\.',
        out,
    ), out
    assert out.count('campaign paused') == 1, out  # announced once, not per poll
    assert re.search(rf'campaign resumed: the driver accepted trial n={STOPPED_IN} after', out)
    lines = progress(out)
    recs = records(bag)
    assert_records_are_the_printed_lines(recs, lines)
    assert [r.n for r in recs] == list(range(1, MAX_TRIALS + 1)), out
    assert all(r.status == 0 for r in recs), out
    # the stopped trial: its aborted attempt plus one that ran; the pause polls cost nothing
    # (retries = 1 would be used up otherwise)
    assert recs[STOPPED_IN - 1].attempts == 2, recs[STOPPED_IN - 1]
    assert [r.attempts for r in recs if r.n != STOPPED_IN] == [1] * (MAX_TRIALS - 1)
    # the robot was retraced to P_S before the next trial ran
    assert 'retracing the U-path' in driver.output(), driver.output()
    messages, _info = check_bag_dir(bag)
    recorded_aborts = [e for e in messages['/softbo/motion_event'] if e.phase == PHASE_ABORTED]
    assert [(e.trial_id, e.reason) for e in recorded_aborts] == [(stopped_id, 'protective stop')]
    assert recs[STOPPED_IN - 1].trial_id != stopped_id  # the retry had an id of its own
    assert wait_until(lambda: not fake.cmd('status')['protective_stopped'], 1)
