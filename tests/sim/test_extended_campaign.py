"""`campaign.sh --space extended` end to end on the simulated lab, with a small budget: the result
block, result.json (best_mean_t_cy_s, best_count, chosen_motion) and the motion file it writes."""

import json
import os
import subprocess

import pytest

from softbo_ur5_driver.motion import load
from softbo_ur5_driver.sim.repeat import motion_from_file

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
pytestmark = pytest.mark.slow  # about 30 s of simulated trials


def campaign_sh(*args, timeout_s):
    """scripts/campaign.sh --space extended with args, its own process -> CompletedProcess."""
    return subprocess.run(
        ['bash', os.path.join(REPO, 'scripts', 'campaign.sh'), '--space', 'extended', *args],
        capture_output=True,
        text=True,
        timeout=timeout_s,
    )


def test_extended_campaign_writes_a_result_with_the_chosen_motion(tmp_path):
    out = tmp_path / 'run'
    run = campaign_sh(
        '--seed', '4', '--budget', '16', '--min-repeats', '3', '--out', str(out), timeout_s=600
    )
    assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-2000:]
    text = run.stdout
    assert '=== softbo campaign (extended space) ===' in text and 'chosen motion  : shaped' in text
    result = json.loads((out / 'result.json').read_text())
    assert result['trials'] <= 16 and result['best_count'] >= 3
    assert result['best_mean_t_cy_s'] < 4.0  # the plain flat-out move rings ~10 s
    lines = [json.loads(x) for x in (out / 'trials.jsonl').read_text().splitlines()]
    assert len(lines) == result['trials']
    probe = [x for x in lines if x['stage'] == 'probe']
    assert len(probe) == 2 and all(x['ringing']['ok'] for x in probe)
    assert 2.7 < result['swing_estimate']['frequency_hz'] < 3.0  # the hand's swing mode
    chosen = motion_from_file(str(out / 'result.json'))
    assert chosen == load(str(out / 'motion.json')) and chosen.shaped
    assert chosen.shapers[0].frequency_hz == pytest.approx(result['swing_estimate']['frequency_hz'])


def test_extended_campaign_refuses_a_budget_that_cannot_hold_its_stages(tmp_path):
    run = campaign_sh('--budget', '5', '--out', str(tmp_path / 'x'), timeout_s=300)
    assert run.returncode == 2 and 'budget 5 is below' in run.stderr
