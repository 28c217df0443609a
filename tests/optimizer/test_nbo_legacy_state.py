"""A campaign state saved by nbo before round 3's options existed still resumes exactly.

The state below was written by the round-2 code (main at ac847a6: paper_shaped, seed 5, 14
trials, the GP already fitted). Its options lack prior_setting_sd, recommend_kappa and the
selection options; resuming it must use the values that code used, not round 3's defaults.
"""
import json

from softbo_optimizer.core.methods import load_optimizer
from softbo_optimizer.core.nbo.method import LEGACY_OPTIONS, NBOOptimizer

ROUND2_STATE = json.loads(
    "{\"format\":1,\"method\":\"nbo\",\"domain\":{\"velocity_mm_s\":[100.0,200.0,300.0,400.0,500.0,600.0,"
    "700.0,800.0,900.0],\"acceleration_mm_s2\":[1500.0,1700.0,1900.0,2100.0,2300.0,2500.0,2700.0,"
    "2900.0,3100.0,3300.0,3500.0,3700.0],\"scaling\":\"unit\"},\"seed\":5,\"options\":{\"max_failures_pe"
    "r_setting\":3,\"max_trials\":null,\"epsilon_s\":0.05,\"stop_statistic\":\"mean\",\"budget_trials\":60"
    ",\"min_trials\":20,\"n_init\":12,\"use_v_over_a\":true,\"calibrate\":true,\"acquisition\":\"kg*\",\"con"
    "firm_trials\":2,\"transform\":\"relative\",\"beta\":2.0,\"design_space\":\"features\",\"ts_every\":0,\"p"
    "rior_length\":0.25,\"noise_shrink_dof\":0.0},\"observations\":[[100.0,1900.0,17.169],[900.0,370"
    "0.0,21.373],[700.0,1500.0,12.837],[100.0,3700.0,16.18],[400.0,3100.0,10.195],[300.0,1500.0"
    ",10.733],[900.0,2500.0,9.111],[500.0,2300.0,10.447],[100.0,2700.0,18.316],[600.0,3700.0,7."
    "739],[200.0,3300.0,15.306],[700.0,2900.0,10.344],[600.0,3700.0,12.75],[900.0,2500.0,8.173]"
    "],\"failures\":[],\"rng\":{\"bit_generator\":\"PCG64\",\"state\":{\"state\":30676048626035773590329718"
    "0624134655564,\"inc\":233193750087604940414945475171846202189},\"has_uint32\":1,\"uinteger\":347"
    "0079269},\"pending\":null,\"pending_decision\":{\"acquisition_value\":null,\"theta\":null,\"delta\":"
    "null,\"tau_th\":null,\"posterior_mean_s\":10.598872180584443,\"posterior_std_s\":1.7867040466536"
    "488},\"last_decision\":{\"acquisition_value\":null,\"theta\":null,\"delta\":null,\"tau_th\":null,\"po"
    "sterior_mean_s\":10.598872180584443,\"posterior_std_s\":1.7867040466536488},\"stop_reason\":nul"
    "l,\"extra\":{\"theta\":[-1.4423354758777873,-1.2596868897380902,-1.3823474826109863,-2.4711098"
    "986881486,-3.5873935874906944,1.161560559725686,-7.0268885165979365],\"belief\":null,\"entrop"
    "y\":\"3712420728229738858\",\"stop_rule\":null}}")
#: What the round-2 code asked next when told these cycle times, and its answer afterwards.
ROUND2_NEXT = [[700.0, 2300.0], [800.0, 2300.0], [500.0, 2900.0], [800.0, 2500.0], [800.0, 2500.0]]
ROUND2_TOLD = [9.358, 9.857, 11.836, 8.676, 8.749]
ROUND2_BEST = [800.0, 2500.0]


def test_round2_state_resumes_with_the_decisions_round2_made():
    assert not set(LEGACY_OPTIONS) & set(ROUND2_STATE["options"])
    opt = load_optimizer(json.loads(json.dumps(ROUND2_STATE)))
    asked = []
    for t_cy_s in ROUND2_TOLD:
        s = opt.ask()
        asked.append([float(s[0]), float(s[1])])
        opt.tell(s, t_cy_s)
    assert asked == ROUND2_NEXT
    assert list(opt.best().setting) == ROUND2_BEST
    for key, value in LEGACY_OPTIONS.items():
        assert opt.options[key] == value


def test_a_state_that_names_the_new_options_keeps_its_own_values():
    state = json.loads(json.dumps(ROUND2_STATE))
    state["options"]["prior_setting_sd"] = 0.2
    assert load_optimizer(state).options["prior_setting_sd"] == 0.2
    assert NBOOptimizer.DEFAULTS.keys() >= LEGACY_OPTIONS.keys()


def test_a_round3_state_resumes_without_the_known_motion_time_it_did_not_have():
    # Round 3 saved linear_trend (True, its default) but had no known motion time: without the
    # key, a resumed campaign must go on with round 3's model, not round 4's.
    from softbo_optimizer.benchmark.landscape import Landscape, landscape_path
    import numpy as np
    world = Landscape.from_csv(landscape_path("mujoco_world"))
    rng = np.random.default_rng(3)
    opt = NBOOptimizer(world.domain, 9, linear_trend=True, known_motion_time=False)
    for _ in range(11):
        s = opt.ask()
        opt.tell(s, world.sample(s, rng))
    state = json.loads(json.dumps(opt.state_dict()))
    for key in ("known_motion_time", "path_d1_mm", "path_d2_mm"):
        del state["options"][key]
    resumed = load_optimizer(state)
    assert resumed.options["known_motion_time"] is False and resumed.motion_time_s(s) is None
    for _ in range(4):
        a, b = opt.ask(), resumed.ask()
        assert a == b
        t = world.sample(a, rng)
        opt.tell(a, t)
        resumed.tell(b, t)
    assert resumed.best() == opt.best()
