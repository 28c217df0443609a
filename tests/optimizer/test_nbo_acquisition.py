"""nbo's acquisition: knowledge gradient values and the space-filling start."""

import numpy as np

from softbo_optimizer.core.nbo.acquisition import knowledge_gradient, maximin_next


def test_kg_is_zero_where_a_trial_cannot_change_the_answer_and_prefers_uncertain_contenders():
    mean = np.array([0.0, 0.1, 5.0, 0.05])
    cov = np.diag([1e-10, 0.04, 0.04, 0.04])
    tried = np.array([True, True, True, False])
    kg = knowledge_gradient(mean, cov, noise_var=0.01, tried=tried, candidates=np.arange(4))
    assert kg[0] < 1e-6  # known exactly: nothing to learn
    assert kg[2] < 1e-6  # hopeless: 25 S.D. behind
    assert kg[1] > 1e-3 and kg[3] > kg[1]  # untried contender closer to the best gains most
    assert np.all(kg >= -1e-12)


def test_kg_matches_a_monte_carlo_estimate():
    rng = np.random.default_rng(0)
    a = rng.normal(size=(5, 5))
    cov = a @ a.T * 0.05
    mean = rng.normal(size=5) * 0.3
    tried = np.array([True, True, False, True, False])
    kg = knowledge_gradient(mean, cov, 0.02, tried, np.arange(5))
    z = rng.standard_normal(200000)
    for x in range(5):
        sig = cov[:, x] / np.sqrt(cov[x, x] + 0.02)
        mask = tried.copy()
        mask[x] = True
        after = (mean[mask][None, :] + np.outer(z, sig[mask])).min(axis=1)
        # 24-point Gauss-Hermite on a piecewise-linear integrand: within ~1 %.
        np.testing.assert_allclose(kg[x], mean[tried].min() - after.mean(), rtol=0.02, atol=2e-3)


def test_maximin_fills_space_and_respects_exclusions():
    x = np.array([[0.0, 0.0], [1.0, 1.0], [0.5, 0.5], [0.0, 1.0], [1.0, 0.0]])
    tried = np.array([True, False, False, False, False])
    allowed = np.ones(5, dtype=bool)
    assert maximin_next(x, tried, allowed, np.random.default_rng(0)) == 1
    allowed[1] = False
    assert maximin_next(x, tried, allowed, np.random.default_rng(0)) in (3, 4)
