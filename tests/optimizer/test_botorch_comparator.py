"""The BoTorch comparator (benchmark only): runs when botorch is installed, explains itself when not."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from softbo_optimizer.benchmark.landscape import Landscape
from softbo_optimizer.core.comparators.botorch_qlognei import INSTALL_HINT, available
from softbo_optimizer.core.methods import BENCHMARK_ONLY, METHODS, make_optimizer

ROOT = Path(__file__).resolve().parents[2]


def _campaign(seed, budget, peek=False):
    land = Landscape.shipped('mujoco_world')
    rng = np.random.default_rng(seed)
    opt = make_optimizer('botorch_qlognei', land.domain, seed, budget_trials=budget)
    asked = []
    while not opt.done:
        s = opt.ask()
        asked.append(land.domain.index_of(s))
        i = asked[-1]
        opt.tell(s, max(0.0, land.mean_s[i] + land.std_s[i] * rng.standard_normal()))
        if peek:
            opt.best()
    return land, opt, asked


def _benchmark(methods, out, env=None):
    """scripts/benchmark on two experiments of `methods`, its output captured."""
    return subprocess.run(
        [
            sys.executable,
            str(ROOT / 'scripts' / 'benchmark'),
            '--methods',
            methods,
            '--experiments',
            '2',
            '--out',
            str(out),
        ],
        capture_output=True,
        text=True,
        timeout=120,
        env=env,
    )


def test_a_campaign_cannot_choose_it():
    assert 'botorch_qlognei' in BENCHMARK_ONLY and 'botorch_qlognei' not in METHODS


@pytest.mark.skipif(
    not available(),
    reason='botorch/torch not installed (optional: '
    'pip install -r requirements-botorch.txt); the comparator test needs them',
)
def test_comparator_finds_a_good_setting_and_repeats_exactly():
    land, opt, asked = _campaign(5, 24)
    assert opt.n_told == 24 and opt.stop_reason.startswith('trial budget (24)')
    assert len(set(asked[:12])) == 12  # the space-filling start
    b = land.domain.index_of(opt.best().setting)
    assert land.mean_s[b] - land.mean_s.min() < 0.5  # the grid spans ~3-10 s
    # Same seed, same decisions; reading best() mid-run (the anytime table does) changes nothing.
    assert _campaign(5, 24, peek=True)[2] == asked


@pytest.mark.skipif(available(), reason='botorch is installed here: the refusal is for its absence')
def test_benchmark_says_how_to_enable_it_when_absent(tmp_path):
    r = _benchmark('botorch_qlognei', tmp_path)
    assert (
        r.returncode != 0 and 'requirements-botorch.txt' in r.stderr and 'Traceback' not in r.stderr
    )


def test_benchmark_refusal_when_torch_cannot_be_imported(tmp_path):
    # A torch that fails to import, first on the path: the state of a machine without it.
    (tmp_path / 'torch').mkdir()
    (tmp_path / 'torch' / '__init__.py').write_text("raise ImportError('No module named torch')\n")
    env = {**os.environ, 'PYTHONPATH': f'{tmp_path}{os.pathsep}{os.environ.get("PYTHONPATH", "")}'}
    r = _benchmark('proposed,botorch_qlognei', tmp_path / 'o', env)
    assert r.returncode != 0 and 'Traceback' not in r.stderr
    assert INSTALL_HINT.split(':')[0] in r.stderr and 'requirements-botorch.txt' in r.stderr
    assert not (tmp_path / 'o' / 'table3.csv').exists()  # nothing ran before the refusal
