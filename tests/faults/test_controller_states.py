"""A campaign on the fake UR controller in each controller state that issue 19 made the driver
refuse (safety stop, Local control, robot not RUNNING, REDUCED mode without limits, another
installation TCP): the campaign pauses before its first trial with the driver's reason,
nothing is sent to the robot while it holds, and it goes on to its cap once the state is
cleared at the "pendant" (the fake's control port). The approach of test_protective_stop.py."""

import json
import re
import time

import pytest
from fault_graph import (
    SETTLED_PEER,
    Fake,
    assert_records_are_the_printed_lines,
    driver_args,
    executable,
    progress,
    records,
    write_params,
)

pytestmark = pytest.mark.slow

MAX_TRIALS = 2
STATES = [
    # (firmware, fault command, a fragment of the reason, command that clears it)
    ('3.15', 'safety SAFEGUARD_STOP', 'safety mode is SAFEGUARD_STOP, not NORMAL', 'safety NORMAL'),
    ('5.11', 'local', 'the robot is in Local control', 'remote'),
    ('3.15', 'robot_mode IDLE', 'robot mode is IDLE, not RUNNING', 'robot_mode RUNNING'),
    ('3.15', 'reduced 100', 'safety mode is REDUCED and no reduced-mode limits', 'safety NORMAL'),
    (
        '3.15',
        'tcp_offset 0 0 150 0 0 0',
        "the installation's TCP is [0.0, 0.0, 150.0] mm",
        'tcp_offset 0 0 0 0 0 0',
    ),
]


def _fake(spawn, firmware):
    proc = spawn(
        [
            executable('softbo_ur5_driver', 'fake_controller'),
            '--secondary-port',
            '0',
            '--control-port',
            '0',
            '--tcp-mm',
            '250,-400,150',
            '--firmware',
            firmware,
        ],
        name='fake_controller',
    )
    assert proc.wait_for_output('"control_port"', 30), proc.output()
    line = next(ln for ln in proc.output().splitlines() if ln.startswith('{'))
    return Fake(proc, json.loads(line))


@pytest.mark.parametrize(
    'firmware, fault, reason, clear', STATES, ids=[s[1].split()[0] for s in STATES]
)
def test_the_campaign_pauses_in_the_state_and_goes_on_once_it_is_cleared(
    tmp_path, spawn, python_exe, free_port, firmware, fault, reason, clear
):
    fake = _fake(spawn, firmware)
    driver = spawn(driver_args(fake, free_port, d1_mm=50.0, d2_mm=150.0), name='driver')
    peer = spawn([python_exe, SETTLED_PEER, '--t-vib-s', '0.5'], name='settled_peer')
    assert driver.wait_for_output('driver ready', 60), driver.output()
    assert peer.wait_for_output('peer ready', 60), peer.output()
    fake.cmd(fault)
    bag = str(tmp_path / 'campaign')
    params = write_params(
        tmp_path / 'optimize.yaml',
        {
            'optimize': {
                'bag_path': bag,
                'max_trials': MAX_TRIALS,
                'seed': 1,
                'retries': 1,
                'retry_delay_s': 0.5,
                'pause_poll_s': 0.5,
                'domain.velocity_min_mm_s': 300.0,
                'domain.velocity_max_mm_s': 400.0,
                'domain.velocity_step_mm_s': 100.0,
                'domain.acceleration_min_mm_s2': 1500.0,
                'domain.acceleration_max_mm_s2': 1700.0,
                'domain.acceleration_step_mm_s2': 200.0,
            }
        },
    )
    opt = spawn(
        [
            executable('softbo_optimizer', 'optimize'),
            '--ros-args',
            '-r',
            '__node:=optimize',
            '--params-file',
            params,
        ],
        name='optimize',
    )
    assert opt.wait_for_output('campaign paused before trial', 60), opt.output() + driver.output()
    time.sleep(2.0)  # 4 of the optimiser's pause polls: still paused
    assert fake.programs() == [], fake.programs()  # nothing went to the robot
    assert progress(opt.output()) == [] and opt.proc.poll() is None, opt.output()
    fake.cmd(clear)
    assert opt.wait(90) == 0, opt.output() + driver.output()[-3000:]
    out = opt.output()
    assert re.search(
        r'campaign paused before trial n=1: .*' + re.escape(reason) + r'.*Nothing moved\.', out
    ), out
    assert out.count('campaign paused') == 1, out
    assert re.search(r'campaign resumed: the driver accepted trial n=1 after', out), out
    recs = records(bag)
    assert_records_are_the_printed_lines(recs, progress(out))
    assert [r.n for r in recs] == list(range(1, MAX_TRIALS + 1)) and all(
        r.status == 0 for r in recs
    )
    assert [r.attempts for r in recs] == [1] * MAX_TRIALS  # the pause cost no attempt
    sent = [p for p in fake.programs() if p['accepted']]
    assert sent and all(p['received_s'] > 0 for p in sent)
