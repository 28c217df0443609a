"""nbo's optional selection phase (OCBA among the top-k) and the replicated-recommendation knob."""
import numpy as np
import pytest

from softbo_optimizer.core.domain import Domain
from softbo_optimizer.core.methods import make_optimizer
from softbo_optimizer.core.nbo.acquisition import ocba_next


def test_ocba_spends_on_the_leader_and_its_close_rival_not_on_a_far_one():
    mean = np.array([5.0, 5.1, 7.0, 9.0])
    var = np.full(4, 1.0)
    cand = np.array([0, 1, 2])
    counts = np.array([3, 3, 3, 0])
    picks = []
    for _ in range(30):
        i = ocba_next(mean, var, counts, cand)
        picks.append(i)
        counts[i] += 1
    assert 3 not in picks                                   # not a candidate
    assert picks.count(2) == 0                              # 2 s behind: 3 trials are plenty
    assert min(picks.count(0), picks.count(1)) >= 10        # the near-tie gets the trials


def test_ocba_gives_a_noisier_rival_more_trials():
    mean = np.array([5.0, 5.5, 5.5])
    var = np.array([1.0, 1.0, 4.0])
    counts = np.zeros(3, dtype=int)
    for _ in range(60):
        counts[ocba_next(mean, var, counts, np.arange(3))] += 1
    assert counts[2] > 2 * counts[1]


def _drive(opt, mean_s, sd_s, n, seed=0):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        s = opt.ask()
        opt.tell(s, float(mean_s[opt.domain.index_of(s)] + sd_s * rng.standard_normal()))
    return opt


def test_selection_phase_only_repeats_tried_settings():
    d = Domain([100.0, 200.0, 300.0, 400.0], [1000.0, 2000.0, 3000.0])
    mean = np.linspace(9.0, 5.0, d.size)
    opt = _drive(make_optimizer("nbo", d, seed=1, n_init=4, select_from=8), mean, 1.0, 8)
    before = opt.counts() > 0
    _drive(opt, mean, 1.0, 10, seed=2)
    assert np.array_equal(opt.counts() > 0, before)        # no new setting once selection starts
    assert opt.counts()[before].sum() == 18


def test_recommend_kappa_prefers_the_replicated_setting_on_a_near_tie():
    d = Domain([100.0, 200.0, 300.0], [1000.0, 2000.0])
    # The times are made up (shorter than the U path's motion time at 100 mm/s), so the model
    # must not take a motion time as known here.
    opts = dict(n_init=2, confirm_trials=1, known_motion_time=False)
    picks = {}
    for kappa in (0.0, 3.0):
        opt = make_optimizer("nbo", d, seed=0, recommend_kappa=kappa, **opts)
        for t in (6.0, 6.8, 5.2, 6.0, 6.6, 5.4, 6.3, 5.7):
            opt.tell((100.0, 1000.0), t)
        opt.tell((300.0, 2000.0), 5.0)        # one lucky-looking trial far from the rest
        for s, t in (((200.0, 1000.0), 7.0), ((100.0, 2000.0), 7.5)):
            opt.tell(s, t)
        picks[kappa] = opt.best().setting
    assert picks[0.0] == (300.0, 2000.0)
    assert picks[3.0] == (100.0, 1000.0)


def test_bad_selection_options_say_what_is_allowed():
    d = Domain.eq28()
    with pytest.raises(ValueError, match="select_share must be in"):
        make_optimizer("nbo", d, select_share=0.0)
    with pytest.raises(ValueError, match="select_top_k must be an integer >= 2"):
        make_optimizer("nbo", d, select_top_k=1)
    with pytest.raises(ValueError, match="recommend_kappa must be"):
        make_optimizer("nbo", d, recommend_kappa=-1.0)
