"""Issue 13 item 2: the README's reference campaign (`bringup` with the shipped
sim_campaign.yaml: MuJoCo lab at 160x90, method proposed, seed 0) run while two CPU hogs
(`while True: pass`, nice 0) compete for the 2 cores for the whole run. The simulated lab has
backpressure (the simulation waits for the camera) and the camera refuses a settle window
with a frame gap, so a loaded machine gives the same campaign as a quiet one, only slower:
the README's v = 700 mm/s, a = 2100 mm/s^2, mean 3.189 s over 10 trials, 36 trials, every one
ok at its first attempt. Prints the wall time (a quiet run of the same campaign takes about
2.7 min on the 2-core machine)."""

import json
import os
import re
import time

import pytest
from fault_graph import executable, records

HOGS = 2
# alone: its hogs are the load it is about; beside other tests they would load those too.
pytestmark = [pytest.mark.slow, pytest.mark.alone]


def test_reference_campaign_under_two_cpu_hogs_gives_the_readme_result(tmp_path, spawn, python_exe):
    hogs = [spawn([python_exe, '-c', 'while True: pass'], name=f'hog{i}') for i in range(HOGS)]
    env = {**os.environ, 'OPENBLAS_NUM_THREADS': '1'}  # as scripts/campaign.sh runs it
    t0 = time.monotonic()
    bringup = spawn(
        [executable('softbo_bringup', 'bringup'), '--runs', str(tmp_path / 'runs'), '--no-report'],
        name='bringup',
        env=env,
        cwd=str(tmp_path),
    )
    code = bringup.wait(3600)
    wall_s = time.monotonic() - t0
    print(f'\nreference campaign under {HOGS} CPU hogs: {wall_s:.0f} s wall clock')
    assert all(h.proc.poll() is None for h in hogs)  # they competed for the whole run
    out = bringup.output()
    run_dir = re.search(r'campaign folder: (\S+)', out).group(1)
    recs = records(os.path.join(run_dir, 'bag'))
    table = [
        (r.n, r.velocity_mm_s, r.acceleration_mm_s2, round(r.t_cy_s, 3), r.attempts, r.reason)
        for r in recs
    ]
    assert code == 0, out[-4000:]
    with open(os.path.join(run_dir, 'result.json')) as f:
        result = json.load(f)
    assert (result['best_velocity_mm_s'], result['best_acceleration_mm_s2']) == (700.0, 2100.0), (
        table
    )
    assert round(result['best_mean_t_cy_s'], 3) == 3.189, table
    assert (result['trials'], result['successful_trials']) == (36, 36), table
    # the same campaign, not merely the same answer: nothing was retried or lost on the way
    assert [(r.n, r.status, r.attempts) for r in recs] == [(n, 0, 1) for n in range(1, 37)], table
