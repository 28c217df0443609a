"""nbo's stopping rule: fires on epsilon and budget at the right moment, with the right reason."""

import numpy as np
import pytest

from softbo_optimizer.core.domain import Domain
from softbo_optimizer.core.methods import make_optimizer
from softbo_optimizer.core.nbo.stopping import belief, should_stop


def test_should_stop_rules():
    b = {'expected_regret_s': 0.05, 'p90_regret_s': 0.3}
    assert should_stop(b, 11, 0.1, 'mean', 12, 60) == (False, None)  # before min_trials
    stop, why = should_stop(b, 12, 0.1, 'mean', 12, 60)
    assert stop and why.startswith('expected regret 0.050 s < epsilon 0.1 s')
    assert should_stop(b, 12, 0.1, 'p90', 12, 60) == (False, None)  # the p90 is 0.3 s
    stop, why = should_stop(b, 60, 0.01, 'mean', 12, 60)
    assert stop and why.startswith('trial budget (60) reached; believed regret 0.050 s')


def test_belief_summarises_draws():
    d = np.concatenate([np.zeros(60), np.linspace(0.1, 1.0, 40)])
    b = belief(d)
    assert b['p_best'] == pytest.approx(0.6)
    assert b['expected_regret_s'] == pytest.approx(np.mean(d))
    assert b['p90_regret_s'] == pytest.approx(np.quantile(d, 0.9))


def _run(opt, mean_s, sd_s, seed=0):
    rng = np.random.default_rng(seed)
    d = opt.domain
    while not opt.done:
        s = opt.ask()
        opt.tell(s, float(mean_s[d.index_of(s)] + sd_s * rng.standard_normal()))
    return opt


def test_epsilon_fires_on_an_easy_landscape_and_the_summary_says_so():
    d = Domain([100.0, 200.0, 300.0], [1000.0, 2000.0])
    mean = np.array([9.0, 8.0, 7.0, 6.0, 5.0, 3.0])
    opt = _run(make_optimizer('nbo', d, seed=2, epsilon_s=0.2, budget_trials=80), mean, 0.05)
    summary = opt.stopping_summary()
    assert summary['stop_rule'] == 'epsilon', summary
    assert summary['expected_regret_s'] < 0.2 and opt.n_told < 80
    assert opt.best().setting == (300.0, 2000.0)
    assert 'epsilon 0.2 s' in opt.stop_reason


def test_budget_fires_when_epsilon_is_out_of_reach():
    d = Domain([100.0, 200.0, 300.0], [1000.0, 2000.0])
    mean = np.array([5.0, 5.1, 5.05, 5.2, 5.0, 5.1])
    opt = _run(
        make_optimizer('nbo', d, seed=2, epsilon_s=0.0, budget_trials=20, n_init=3), mean, 1.0
    )
    assert opt.n_told == 20
    s = opt.stopping_summary()
    assert s['stop_rule'] == 'budget' and s['expected_regret_s'] > 0
    assert opt.stop_reason.startswith('trial budget (20) reached')


def test_bad_options_say_what_is_allowed():
    d = Domain.eq28()
    with pytest.raises(ValueError, match='epsilon_s must be'):
        make_optimizer('nbo', d, epsilon_s=-1.0)
    with pytest.raises(ValueError, match='stop_statistic must be one of'):
        make_optimizer('nbo', d, stop_statistic='median')
    with pytest.raises(ValueError, match='budget_trials must be an integer >= 1'):
        make_optimizer('nbo', d, budget_trials=0)
