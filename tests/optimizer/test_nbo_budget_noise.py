"""nbo's default budget and its optional per-setting noise model."""
import numpy as np
import pytest

from softbo_optimizer.benchmark.landscape import Landscape
from softbo_optimizer.core.methods import make_optimizer
from softbo_optimizer.core.nbo.model import Data, Posterior, fit, shrunk_noise_var
from softbo_optimizer.core.nbo.features import features


@pytest.mark.slow   # a 60-trial campaign
def test_default_campaign_does_not_stop_at_30_trials_while_believing_it_is_far_off():
    # paper_shaped: trial S.D. 1.3-1.7 s against 0.3 s gaps. At 30 trials the model still
    # believes a regret of ~0.9 s, so only a budget can stop it there; the default budget (60,
    # the paper method's 90th-percentile spend) lets it go on.
    land = Landscape.shipped("paper_shaped")
    rng = np.random.default_rng(4)
    opt = make_optimizer("nbo", land.domain, seed=4)
    while opt.n_told < 30:
        s = opt.ask()
        i = land.domain.index_of(s)
        opt.tell(s, max(0.0, land.mean_s[i] + land.std_s[i] * rng.standard_normal()))
    summary = opt.stopping_summary()
    assert summary["expected_regret_s"] > summary["epsilon_s"]
    assert not opt.done and summary["budget_trials"] == 60


def test_shrunk_noise_moves_from_pooled_to_the_settings_own_scatter():
    data = Data.from_trials([0, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 2, 2], [5.0] + [4.0, 4.01] * 5 + [6.0, 8.0],
                            transform="relative")
    pooled = 0.04
    v = shrunk_noise_var(data, pooled, dof=4.0)
    assert v[0] == pytest.approx(pooled)                      # one trial: nothing of its own
    assert v[1] < 0.5 * pooled                                # ten quiet repeats: mostly its own
    assert v[2] > pooled                                      # two far-apart trials: noisier
    assert np.allclose(shrunk_noise_var(data, pooled, dof=1e9), pooled)


def test_per_setting_noise_narrows_a_quiet_well_repeated_setting():
    land = Landscape.shipped("mujoco_world")
    x = features(land.domain)
    rng = np.random.default_rng(1)
    idx = list(range(0, 108, 9)) + [40] * 8
    t = [land.mean_s[i] + (0.01 if i == 40 else 0.8) * rng.standard_normal() for i in idx]
    idx += [0] * 6
    t += [land.mean_s[0] + 0.8 * rng.standard_normal() for _ in range(6)]
    data = Data.from_trials(idx, t, "relative")
    theta = fit(x, data)
    pooled, own = Posterior(x, data, theta), Posterior(x, data, theta, shrink_dof=4.0)
    assert own.noise_var_at[40] < 0.5 * pooled.noise_var_at[40]
    assert own.std_s()[40] < pooled.std_s()[40]
    assert own.noise_var_at[5] == pytest.approx(pooled.noise_var)    # untried: the pooled noise
