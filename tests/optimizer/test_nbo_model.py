"""nbo's GP: the MAP fit recovers a known noise level; gradient; per-setting effect; calibration."""

import numpy as np
import pytest
from scipy.optimize import approx_fprime

from softbo_optimizer.core.domain import Domain
from softbo_optimizer.core.nbo.features import features
from softbo_optimizer.core.nbo.model import Data, Hyper, Posterior, fit, neg_log_posterior


@pytest.fixture(scope='module')
def x():
    return features(Domain.eq28())


def _trials(x, noise_sd_s, n, seed):
    """Cycle times around 10 s with Gaussian trial noise of noise_sd_s seconds."""
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, x.shape[0], n)
    f = 10.0 * (1.0 + 0.4 * x[idx, 0] - 0.3 * x[idx, 1] ** 2)
    return idx, f + noise_sd_s * rng.standard_normal(n)


@pytest.mark.parametrize('noise_sd_s', [0.3, 1.0, 2.5])
def test_fit_recovers_a_known_noise_level(x, noise_sd_s):
    idx, t = _trials(x, noise_sd_s, 150, seed=3)
    data = Data.from_trials(idx, t)
    theta = fit(x, data)
    fitted_s = float(np.sqrt(np.exp(theta[x.shape[1] + 1]))) * data.scale_s
    assert fitted_s == pytest.approx(noise_sd_s, rel=0.25)


def test_grouping_keeps_the_within_setting_scatter():
    d = Data.from_trials([4, 4, 4, 7], [2.0, 3.0, 4.0, 5.0])
    assert d.index.tolist() == [4, 7] and d.count.tolist() == [3, 1]
    assert d.scale_s == pytest.approx(3.5)
    assert d.mean[0] == pytest.approx(3.0 / 3.5)
    assert d.ss[0] == pytest.approx(2.0 / 3.5**2) and d.ss[1] == 0.0


def test_gradient_matches_finite_differences(x):
    idx, t = _trials(x, 1.0, 40, seed=0)
    data = Data.from_trials(idx, t)
    theta = Hyper.default(x.shape[1], data) + np.random.default_rng(1).normal(
        0, 0.3, x.shape[1] + 4
    )
    analytic = neg_log_posterior(theta, x, data)[1]
    numeric = approx_fprime(theta, lambda th: neg_log_posterior(th, x, data)[0], 1e-6)
    np.testing.assert_allclose(analytic, numeric, rtol=1e-3, atol=1e-3)


def test_posterior_interpolates_repeated_settings_and_is_wide_far_away(x):
    idx = [0] * 10 + [107] * 10
    t = [5.0] * 10 + [9.0] * 10
    t = np.array(t) + np.tile(np.linspace(-0.1, 0.1, 10), 2)
    data = Data.from_trials(idx, t)
    post = Posterior(x, data, fit(x, data))
    est = post.expected_t_cy_s()
    assert est[0] == pytest.approx(5.0, abs=0.1) and est[107] == pytest.approx(9.0, abs=0.1)
    sd = post.std_s()
    assert sd[54] > 3 * max(sd[0], sd[107])


def test_calibration_factor_flags_a_model_surprised_by_its_data(x):
    idx = np.arange(0, 108, 3)
    data = Data.from_trials(idx, 5.0 + np.where(idx % 2 == 0, 2.0, -2.0))
    fitted = fit(x, data)
    # Force a smooth, nearly noise-free model: leave-one-out errors are then far too big.
    dim = x.shape[1]
    stiff = fitted.copy()
    stiff[:dim] = np.log(0.6)
    stiff[dim + 1] = stiff[dim + 3] = np.log(1e-6)
    stiff[dim] = np.log(0.01)
    assert Posterior(x, data, stiff).calibration_factor() > 3.0
    assert Posterior(x, data, fitted).calibration_factor() < 3.0
