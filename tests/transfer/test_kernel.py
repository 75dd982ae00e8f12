"""The compiled sub-step of the servo-hydraulic plant against its plain-Python reference.

Both paths run the same equations in the same floating-point order, so the
test asks for equality to the last bit, over enough sub-steps that every
transducer draws a second block of noise (more than 8192 readings).
"""

import numpy as np
import pytest

from vlab.core.errors import ScenarioError
from vlab.scenarios.build import build_experiment
from vlab.scenarios.loader import load_scenario
from vlab.transfer import kernel

pytest.importorskip("numba")


def _plants(name, *overrides):
    out = []
    for k in ("reference", "compiled"):
        plant = build_experiment(load_scenario(name, [f"kernels={k}", *overrides])).executive.plant
        plant.reset()
        out.append(plant)
    return out


def _drive(ref, com, n_sub, amplitude):
    """Both plants through ``n_sub`` sub-steps of a 3 Hz sine command; the first difference."""
    for i in range(n_sub):
        c = np.full(ref._n_if, amplitude * np.sin(2 * np.pi * 3.0 * i * ref.sub_step_s))
        for p in (ref, com):
            p.command(c)
            p.advance()
        a, b = ref.measure(), com.measure()
        if not (np.array_equal(ref.data.qpos, com.data.qpos) and np.array_equal(a.disp_m, b.disp_m)
                and np.array_equal(a.force_N, b.force_N)):
            return i
    return None


@pytest.mark.parametrize("name, overrides, n_sub, amplitude_m", [
    ("test-a", (), 4000, 4e-3),       # one actuator, 0.5 ms DSP step: 2-3 control periods each
    ("mdof10", (), 9000, 0.0),        # interface held, excitation actuator on its drive
    ("test-c", (), 9000, 0.0),        # two coupled interface actuators, held
    ("test-a", ("controller.i_gain_per_s=0.5", "controller.lag_s=2e-4",
                "controller.d_gain_s=1e-5"), 4000, 4e-3),  # every term of the PIDL law
])
def test_compiled_sub_step_equals_the_reference_to_the_last_bit(name, overrides, n_sub,
                                                                amplitude_m):
    ref, com = _plants(name, *overrides)
    assert (ref.kernels, com.kernels) == ("reference", "compiled")
    reads = n_sub * com._per_sub // com._phys  # LVDT readings of the 8800 loop
    assert reads > 8192  # so that every feedback transducer draws a second noise block
    assert _drive(ref, com, n_sub, amplitude_m) is None
    assert ref.data.time == com.data.time and ref.data.time > 0.5
    # the channel objects, read back from the packed arrays, hold the same state
    for ch in ref.actuator_names:
        assert ref.channel_state(ch) == com.channel_state(ch)


@pytest.mark.parametrize("kernels", ["reference", "compiled"])
def test_batched_sub_steps_equal_single_ones_up_to_the_trip(kernels):
    """``advance_many`` (10 sub-steps a call) against ``advance`` + ``measure``, through a trip."""
    ref = _plants("test-a", "interlock.force_kN=0.3")[0]
    (bat,) = [p for p in _plants("test-a", "interlock.force_kN=0.3") if p.kernels == kernels]
    t = np.arange(4000) * ref.sub_step_s
    cmds = (6e-3 * np.sin(2 * np.pi * 4.0 * t))[:, None]
    out = np.full((10, 1, 4), np.nan)
    single, trip_single, trip_batch, batched = [], None, None, []
    for row in cmds:
        ref.command(row)
        try:
            ref.advance()
        except Exception as exc:
            trip_single = (str(exc), ref.data.time)
            break
        y = ref.measure()
        single.append((y.disp_m[0], y.vel_m_s[0], y.acc_m_s2[0], y.force_N[0]))
    for k in range(0, len(cmds), 10):
        n_done, trip = bat.advance_many(cmds[k:k + 10], out)
        batched += [tuple(out[i, 0]) for i in range(n_done)]
        if trip is not None:
            trip_batch = (str(trip), bat.data.time)
            break
    assert trip_single is not None and "force limit" in trip_single[0]
    assert trip_batch == trip_single
    assert batched == single and len(single) > 100


def test_a_second_run_after_reset_repeats_the_first():
    _, com = _plants("test-a")
    first = [(_step(com), float(com.data.qpos[0])) for _ in range(500)]
    com.reset()
    again = [(_step(com), float(com.data.qpos[0])) for _ in range(500)]
    assert first == again


def _step(plant):
    plant.command(np.full(plant._n_if, 2e-3))
    plant.advance()
    return float(plant.measure().force_N[0])


def test_interlock_trips_the_same_way():
    ref, com = _plants("test-a", "interlock.force_kN=0.6")
    reasons = []
    for p in (ref, com):
        try:
            for _ in range(4000):
                p.command(np.full(p._n_if, 0.02))
                p.advance()
        except Exception as exc:  # TestAborted
            reasons.append((type(exc).__name__, str(exc), p.data.time))
    assert len(reasons) == 2 and reasons[0] == reasons[1]
    assert reasons[0][0] == "TestAborted" and "limit" in reasons[0][1]


def test_without_numba_the_reference_runs_with_a_notice(monkeypatch, capsys):
    import sys

    monkeypatch.setattr(kernel, "_COMPILED", [])
    monkeypatch.setitem(sys.modules, "numba", None)
    _, plant = _plants("test-a")
    assert plant.kernels == "reference"
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "reference Python path" in err


def test_column_rig_runs_the_reference():
    plant = build_experiment(load_scenario("column-elcentro", [])).executive.plant
    assert plant.kernels == "reference"


def test_unknown_kernels_setting_is_bad_input():
    with pytest.raises(ScenarioError, match="kernels"):
        build_experiment(load_scenario("test-a", ["kernels=fast"]))
