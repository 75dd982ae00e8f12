"""Tornado of assumed inputs (vlab.margins.sensitivity)."""

import math

import pytest

from vlab.core.errors import ScenarioError
from vlab.margins.sensitivity import (
    ASSUMED,
    AssumedParam,
    applicable,
    base_value,
    format_tornado,
    tornado,
)
from vlab.scenarios.loader import load_scenario

# --- an analytic edge: a delay acts on a spring k as a negative damping k*dtau (Horiuchi
# et al. 1996; the reference thesis, section 5.1): a numerical mass with damping c on a
# physical spring k through an actuator of true delay tau0 and a constant compensation
# estimate is stable while c > k (tau0 - estimate), so the smallest stable estimate is
# tau0 - c / k.
SDOF = {"sdof.c_N_s_m": 100.0, "sdof.k_N_m": 62.0e3, "sdof.true_delay_ms": 4.7}


def sdof_edge(overrides):
    p = dict(SDOF)
    for o in overrides:
        k, v = o.split("=")
        p[k] = float(v)
    if p["sdof.c_N_s_m"] <= 0:
        return None  # undamped: no estimate short of the true delay is stable
    return p["sdof.true_delay_ms"] - 1e3 * p["sdof.c_N_s_m"] / p["sdof.k_N_m"]


SDOF_ASSUMED = (
    AssumedParam("sdof.k_N_m", SDOF["sdof.k_N_m"], relative=0.1, plants=("any",)),
    AssumedParam("sdof.c_N_s_m", SDOF["sdof.c_N_s_m"], relative=0.5, plants=("any",)),
    AssumedParam("sdof.true_delay_ms", SDOF["sdof.true_delay_ms"], absolute=0.2,
                 plants=("any",)),
)


def test_tornado_orders_the_sdof_inputs_by_their_swing():
    rows = tornado(sdof_edge, [], SDOF_ASSUMED)
    assert [r.key for r in rows] == ["sdof.c_N_s_m", "sdof.true_delay_ms", "sdof.k_N_m"]
    c, tau, k = rows
    cover = 1e3 * 100.0 / 62.0e3  # c/k = 1.613 ms
    assert (c.value_lo, c.value_hi) == (50.0, 150.0)
    # more damping: a smaller estimate is still stable
    assert c.edge_lo == pytest.approx(4.7 - 0.5 * cover)
    assert c.edge_hi == pytest.approx(4.7 - 1.5 * cover)
    assert c.swing == pytest.approx(cover)
    assert tau.swing == pytest.approx(0.4)  # the edge follows the true delay one for one
    assert k.swing == pytest.approx(cover * (1 / 0.9 - 1 / 1.1))
    text = format_tornado(rows, sdof_edge([]), "ms")
    assert text.splitlines()[0] == "base edge: 3.087 ms"
    assert text.splitlines()[2].startswith("sdof.c_N_s_m")


def test_no_edge_sorts_first_and_low_side_is_clipped():
    p = AssumedParam("sdof.c_N_s_m", 100.0, absolute=150.0, plants=("any",))
    assert p.values(100.0) == (0.0, 250.0)
    rows = tornado(sdof_edge, [], (SDOF_ASSUMED[0], p))
    assert rows[0].key == "sdof.c_N_s_m" and rows[0].edge_lo is None
    assert math.isinf(rows[0].swing) and rows[0].to_dict()["swing"] is None


def test_bad_perturbation_is_a_scenario_error():
    with pytest.raises(ScenarioError):
        AssumedParam("x", 1.0)
    with pytest.raises(ScenarioError):
        AssumedParam("x", 1.0, relative=-0.5)


def test_assumed_keys_exist_and_defaults_are_the_models():
    from vlab.rigs import params as rp
    from vlab.transfer.actuator import ActuatorParams
    from vlab.transfer.controller import ControllerParams

    sc = load_scenario("delay-estimate", [])
    act, ctl = ActuatorParams(), ControllerParams()
    for p in ASSUMED:
        section, name = p.key.split(".", 1)
        if section == "actuator":
            assert p.default == getattr(act, name)
        elif section == "controller":
            assert p.default == getattr(ctl, name)
        if applicable(p, sc):
            lo, hi = p.values(base_value(p, sc))
            for v in (lo, hi):  # the perturbed value is a valid override, read back
                assert load_scenario("delay-estimate", [f"{p.key}={v!r}"]).get(p.key) == v
    applied = {p.key for p in ASSUMED if applicable(p, sc)}
    assert {"rig.bearing_damping_N_s_m", "rig.coulomb_N", "controller.dp_gain"} <= applied
    assert "rig.hinge_damping_s" not in applied  # a column-rig input
    assert base_value(ASSUMED[0], sc) == rp.BEARING_DAMPING_N_S_M
    # a Chapter 4 specimen fixes its own bearing values: the rig keys are skipped
    bare = load_scenario("actuator-bare", [])
    assert not applicable(ASSUMED[0], bare) and applicable(ASSUMED[3], bare)


def test_rig_dissipation_keys_reach_a_named_configuration():
    from vlab.rigs.configs import preliminary_3_3, with_dissipation

    cfg = with_dissipation(preliminary_3_3(), bearing_damping_N_s_m=50.0, coulomb_N=[40.0],
                           spring_damping_N_s_m=5.0)
    assert cfg.carriages[0].damping_N_s_m == 50.0 and cfg.carriages[0].friction_N == 40.0
    assert cfg.springs[0].damping_N_s_m == 5.0 and cfg.springs[1] is None
    with pytest.raises(ScenarioError, match="rig.coulomb_N"):
        with_dissipation(preliminary_3_3(), coulomb_N=[1.0, 2.0])
    with pytest.raises(ScenarioError, match="rig.bearing_damping_N_s_m"):
        with_dissipation(preliminary_3_3(), bearing_damping_N_s_m=-1.0)


@pytest.mark.slow
def test_delay_estimate_edge_lies_near_the_reference():
    """Section 4.2: 3.0 ms goes unstable at the second mode; vlab's edge is 3.15 ms
    (docs/actuator-calibration.md), so 3.0 ms aborts and 3.3 ms completes (two 40 s runs)."""
    from vlab.analysis.metrics import rms_crit
    from vlab.scenarios.build import build_experiment

    def run(delay_ms):
        sc = load_scenario("delay-estimate", [f"compensation.delay_ms={delay_ms}"])
        exp = build_experiment(sc)
        return exp.executive.run(exp.duration_s)

    short, fine = run(3.0), run(3.3)
    assert short.status == "aborted" and "velocity" in short.abort_reason
    assert short.abort_time_s > 28.0  # past the first mode: the second mode runs away
    assert fine.status == "completed"
    assert rms_crit(fine.d_act[:, 0], fine.d_des[:, 0]) < 8.0
