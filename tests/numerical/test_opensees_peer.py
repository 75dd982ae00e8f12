"""A peer, side by side: vlab against OpenSeesPy on the 40 % 20-storey building (chapter 7).

The whole building (``building_20storey(0.4).full``) under the PEER El
Centro 1940 N-S record scaled by 0.4, 40 s at the record step of 10 ms:
vlab's ``caam`` against OpenSees' ``Newmark 0.5 0.25`` and vlab's
``newmark-explicit`` against OpenSees' ``NewmarkExplicit 0.5``, same masses,
storey stiffnesses, stiffness-proportional damping and time step.  The
solvers live in ``vlab/analysis/opensees_peer.py`` (the timing table of
``docs/peer-opensees.md``).

Compared quantities: the peak absolute roof displacement and the RMS over
the run of *each* storey drift ``d_i - d_{i-1}`` (ground at zero); every
storey is asserted, not only an aggregate.

Needs OpenSeesPy, whose Linux wheel links Debian's ``libblas3`` and
``liblapack3``; without them the module is skipped.
"""

from __future__ import annotations

import numpy as np
import pytest

pytestmark = pytest.mark.opensees

try:
    import openseespy.opensees as ops
except (ImportError, RuntimeError) as exc:  # RuntimeError: the wheel's libblas.so.3 is missing
    pytest.skip(
        f"openseespy cannot be imported ({exc}); install it and Debian's libblas3 liblapack3",
        allow_module_level=True,
    )

from vlab.analysis import opensees_peer as peer  # noqa: E402 - after the skip above

TOL = 0.005  # 0.5 % (docs/peer-opensees.md)


@pytest.fixture(scope="module")
def case():
    b, chain, gm, n_steps = peer.setup(peer.DT)
    model = b.full
    a0 = np.linalg.solve(model.M, model.ground_force(gm(0.0)))
    return b, chain, gm, n_steps, a0


@pytest.fixture(scope="module")
def runs(case):
    b, chain, gm, n_steps, a0 = case
    out = {}
    for name, cmd in peer.PAIRS.items():
        dv = peer.vlab_run(name, b.full, gm, peer.DT, n_steps)
        do = peer.opensees_run(cmd, chain, gm, peer.DT, n_steps, initial_accel=a0)
        out[name] = (peer.metrics(dv), peer.metrics(do), dv, do)
    return out


def test_chain_matches_the_vlab_model(case):
    """Storey stiffness 31 640 N/mm, 20 828 kg floors, 2 % stiffness-proportional damping."""
    b, chain, *_ = case
    assert chain.mass_kg == pytest.approx(np.full(20, b.storey_mass_kg), rel=1e-12)
    k = np.full(20, b.storey_stiffness_N_m)
    assert chain.storey_stiffness_N_m == pytest.approx(k, rel=1e-9)
    assert chain.beta_k == pytest.approx(b.storey_damping_N_s_m / b.storey_stiffness_N_m, rel=1e-9)
    w1 = np.sqrt(np.min(np.linalg.eigvals(np.linalg.solve(b.full.M, b.full.K0)).real))
    assert chain.beta_k * w1 / 2 == pytest.approx(0.02, rel=1e-6)


def test_opensees_assembles_the_same_newmark_matrix(case):
    """Damping counted once: OpenSees' A = K + C gamma/(beta dt) + M/(beta dt^2) equals vlab's.

    ``zeroLength`` elements leave Rayleigh damping out unless ``-doRayleigh
    1``; with ``rayleigh(0, a1, 0, 0)`` the damping is on the current
    stiffness only.
    """
    b, chain, *_ = case
    model, dt = b.full, peer.DT
    ops.wipe()
    ops.model("basic", "-ndm", 1, "-ndf", 1)
    ops.node(0, 0.0)
    ops.fix(0, 1)
    for i in range(1, 21):
        ops.node(i, 0.0)
        ops.mass(i, float(chain.mass_kg[i - 1]))
        ops.uniaxialMaterial("Elastic", i, float(chain.storey_stiffness_N_m[i - 1]))
        ops.element("zeroLength", i, i - 1, i, "-mat", i, "-dir", 1, "-doRayleigh", 1)
    ops.rayleigh(0.0, chain.beta_k, 0.0, 0.0)
    ops.timeSeries("Constant", 1)
    ops.pattern("Plain", 1, 1)
    ops.constraints("Plain")
    ops.numberer("Plain")
    ops.system("FullGeneral")
    ops.algorithm("Linear")
    ops.integrator("Newmark", 0.5, 0.25)
    ops.analysis("Transient")
    assert ops.analyze(1, dt) == 0
    A = np.array(ops.printA("-ret")).reshape(20, 20)
    ops.wipe()
    A_vlab = model.K0 + 0.5 / (0.25 * dt) * model.C + model.M / (0.25 * dt * dt)
    assert np.max(np.abs(A - A_vlab)) <= 1e-12 * np.abs(A_vlab).max()


@pytest.mark.parametrize("name", list(peer.PAIRS))
def test_peak_roof_and_rms_drift_agree(runs, name):
    """Within 0.5 %; in fact to round-off: the difference equations are the same."""
    mv, mo, dv, do = runs[name]
    assert mv["peak_roof_m"] == pytest.approx(mo["peak_roof_m"], rel=TOL)
    assert mv["rms_drift_m"] == pytest.approx(mo["rms_drift_m"], rel=TOL)  # every storey
    assert mv["rms_drift_all_m"] == pytest.approx(mo["rms_drift_all_m"], rel=TOL)
    # same schemes, same start: the histories match to round-off (measured ~1e-9)
    assert np.max(np.abs(dv - do)) <= 1e-6 * np.max(np.abs(do))


def test_peak_roof_is_of_the_thesis_order(runs):
    """Peak roof displacement ~121 mm, in a loose 100-300 mm band around the thesis' +-180 mm.

    Loose because section 7.4's +-180 mm is a hybrid test: a physical
    column of 693-702 N/mm (not the model's 801), a first frequency quoted
    as 0.5 Hz (the model gives 0.475 Hz), Table 7.1's rounded 434 kN s/m
    damping and possibly another digitisation of El Centro; a 20-storey
    response near resonance is sensitive to all of them.
    """
    for mv, mo, *_ in runs.values():
        assert 0.100 < mv["peak_roof_m"] < 0.300
        assert 0.100 < mo["peak_roof_m"] < 0.300
