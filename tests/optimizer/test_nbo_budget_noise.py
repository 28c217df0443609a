"""nbo's default budget: it does not stop while it believes it is far off."""

import numpy as np
import pytest

from softbo_optimizer.benchmark.landscape import Landscape
from softbo_optimizer.core.methods import make_optimizer


@pytest.mark.slow  # a 60-trial campaign
def test_default_campaign_does_not_stop_at_30_trials_while_believing_it_is_far_off():
    # paper_shaped: trial S.D. 1.3-1.7 s against 0.3 s gaps. At 30 trials the model still
    # believes a regret of ~0.9 s, so only a budget can stop it there; the default budget (60,
    # the paper method's 90th-percentile spend) lets it go on.
    land = Landscape.shipped('paper_shaped')
    rng = np.random.default_rng(4)
    opt = make_optimizer('nbo', land.domain, seed=4)
    while opt.n_told < 30:
        s = opt.ask()
        i = land.domain.index_of(s)
        opt.tell(s, max(0.0, land.mean_s[i] + land.std_s[i] * rng.standard_normal()))
    summary = opt.stopping_summary()
    assert summary['expected_regret_s'] > summary['epsilon_s']
    assert not opt.done and summary['budget_trials'] == 60
