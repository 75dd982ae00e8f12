"""vlab against OpenSeesPy, side by side: the 40 % 20-storey building under El Centro.

The whole building of chapter 7 (``building_20storey(0.4).full``: every
column numerical, no interface DOF) is driven by the PEER El Centro 1940 N-S
record scaled by 0.4 and solved

* by vlab's ``caam`` (Eq. 6.11-6.19; with no physical substructure it is the
  implicit Newmark ``beta = 1/4``, ``gamma = 1/2``) and ``newmark-explicit``
  (Eq. 6.4), stepped directly through the RTS life cycle, and
* by OpenSeesPy's ``Newmark 0.5 0.25`` and ``NewmarkExplicit 0.5`` on the
  same shear chain (21 nodes, ``zeroLength`` springs with the storey
  stiffness read from vlab's ``K0``, lumped masses, ``rayleigh 0 a1 0 0``
  with vlab's stiffness-proportional factor ``a1 = C / K0``), at the same
  time step.

Compared: the peak absolute roof displacement and the RMS of each storey
drift over the run.  Run ``python -m vlab.analysis.opensees_peer`` for the
markdown table of ``docs/peer-opensees.md`` (wall times: best of 3); ``vlab
bench`` times one step of each side (:func:`step_costs`).  The numerical test
``tests/numerical/test_opensees_peer.py`` uses the solvers below.  OpenSeesPy
(imported only when :func:`opensees_run` is called) needs Debian's
``libblas3`` and ``liblapack3``.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass

import numpy as np

from vlab.hybrid.excitation import GroundMotion, load_ground_motion
from vlab.numerical.buildings import building_20storey
from vlab.numerical.integrators import make_integrator
from vlab.numerical.model import StructuralModel

__all__ = ["PAIRS", "ChainProperties", "chain_properties", "drifts", "metrics", "opensees_run",
           "setup", "step_costs", "vlab_run"]

RECORD = "elcentro_1940_ns_peer"
RECORD_SCALE = 0.4
DT = 0.01  # s, the record step
#: vlab integrator -> OpenSees integrator command
PAIRS = {
    "caam": ("Newmark", 0.5, 0.25),
    "newmark-explicit": ("NewmarkExplicit", 0.5),
}


@dataclass(frozen=True)
class ChainProperties:
    """The building as a shear chain: what OpenSees needs (SI units)."""

    mass_kg: np.ndarray  # (n,) floor masses
    storey_stiffness_N_m: np.ndarray  # (n,) storey i joins floor i-1 (0: ground) and i
    beta_k: float  # C = beta_k K0 (s)


def chain_properties(model: StructuralModel) -> ChainProperties:
    """Read masses, storey stiffnesses and the stiffness-proportional factor from vlab.

    Checks that ``M`` is diagonal, that ``K0`` is the tridiagonal matrix of
    the chain and that ``C = beta_k K0``; raises ``ValueError`` otherwise.
    """
    M, K, C = model.M, model.K0, model.C
    n = model.n_dof
    if np.count_nonzero(M - np.diag(np.diag(M))):
        raise ValueError("mass matrix is not diagonal")
    k = np.empty(n)
    k[1:] = -np.diag(K, 1)
    k[0] = K[0, 0] - k[1]
    K_chain = np.diag(k + np.append(k[1:], 0.0)) - np.diag(k[1:], 1) - np.diag(k[1:], -1)
    if not np.allclose(K_chain, K, rtol=1e-12, atol=1e-9 * np.abs(K).max()):
        raise ValueError("K0 is not a shear chain")
    beta_k = float(C[0, 1] / K[0, 1])
    if not np.allclose(C, beta_k * K, rtol=1e-12, atol=1e-9 * np.abs(C).max()):
        raise ValueError("C is not stiffness proportional")
    return ChainProperties(np.diag(M).copy(), k, beta_k)


def vlab_run(
    name: str, model: StructuralModel, gm: GroundMotion, dt: float, n_steps: int, substeps: int = 1
) -> np.ndarray:
    """Floor displacements (m, relative to the ground), ``(n_steps + 1, n)``, by a vlab integrator.

    The RTS life cycle with no physical substructure: the interface force
    is the empty vector.  The initial acceleration is vlab's equilibrium one
    at ``t = 0`` (``M a0 = -M iota a_g(0)``).
    """
    integ = make_integrator(name, model, dt, substeps=substeps)
    f0 = np.zeros(model.n_interface)
    integ.start(F0=model.ground_force(gm(0.0)))
    out = np.empty((n_steps + 1, model.n_dof))
    out[0] = integ.d
    sub = integ.substep_feedback
    for n in range(1, n_steps + 1):
        integ.target(model.ground_force(gm(n * dt)))
        if sub:
            for k in range(1, integ.p + 1):
                integ.substep_target(k, f0)
        integ.complete(f0)
        out[n] = integ.d
    return out


def opensees_run(
    integrator: tuple,
    chain: ChainProperties,
    gm: GroundMotion,
    dt: float,
    n_steps: int,
    initial_accel: np.ndarray | None = None,
) -> np.ndarray:
    """Floor displacements (m, relative), ``(n_steps + 1, n)``, by OpenSeesPy.

    ``integrator`` is the OpenSees command, e.g. ``("Newmark", 0.5, 0.25)``.
    ``initial_accel`` (m/s^2, relative, per floor) is committed at ``t = 0``
    with ``setNodeAccel`` -- OpenSees otherwise starts from zero acceleration
    while vlab starts from equilibrium with ``a_g(0) != 0``.
    """
    import openseespy.opensees as ops

    n = chain.mass_kg.size
    ops.wipe()
    ops.model("basic", "-ndm", 1, "-ndf", 1)
    ops.node(0, 0.0)
    ops.fix(0, 1)
    for i in range(1, n + 1):
        ops.node(i, 0.0)
        ops.mass(i, float(chain.mass_kg[i - 1]))
        ops.uniaxialMaterial("Elastic", i, float(chain.storey_stiffness_N_m[i - 1]))
        # zeroLength elements leave Rayleigh damping out unless told otherwise
        ops.element("zeroLength", i, i - 1, i, "-mat", i, "-dir", 1, "-doRayleigh", 1)
    # betaK on the current stiffness only (elastic: current = initial = committed),
    # so the damping is counted once
    ops.rayleigh(0.0, chain.beta_k, 0.0, 0.0)
    t0 = float(gm.time_s[0])
    if abs(t0) > 1e-12 or np.ptp(np.diff(gm.time_s)) > 1e-9:
        raise ValueError("the record must be sampled uniformly from t = 0")
    rec_dt = float(gm.time_s[1] - gm.time_s[0])
    ops.timeSeries("Path", 1, "-dt", rec_dt, "-values", *map(float, gm.accel_m_s2), "-factor", 1.0)
    ops.pattern("UniformExcitation", 1, 1, "-accel", 1)
    ops.constraints("Plain")
    ops.numberer("Plain")
    ops.system("BandGeneral")
    ops.algorithm("Linear")
    ops.integrator(*integrator)
    ops.analysis("Transient")
    if initial_accel is not None:
        for i in range(1, n + 1):
            ops.setNodeAccel(i, 1, float(initial_accel[i - 1]), "-commit")
    out = np.zeros((n_steps + 1, n))
    nodes = range(1, n + 1)
    for s in range(1, n_steps + 1):
        if ops.analyze(1, dt) != 0:
            raise RuntimeError(f"OpenSees analyze failed at step {s}")
        out[s] = [ops.nodeDisp(j, 1) for j in nodes]
    ops.wipe()
    return out


def drifts(d: np.ndarray) -> np.ndarray:
    """Storey drifts (m), ``d_i - d_{i-1}`` with the ground at zero, same shape as ``d``."""
    return np.diff(d, axis=1, prepend=0.0)


def metrics(d: np.ndarray) -> dict[str, object]:
    """Peak |roof displacement| (m), RMS of each storey drift (m) and their RMS over storeys."""
    rms = np.sqrt(np.mean(drifts(d) ** 2, axis=0))
    return {
        "peak_roof_m": float(np.max(np.abs(d[:, -1]))),
        "rms_drift_m": rms,
        "rms_drift_all_m": float(np.sqrt(np.mean(rms**2))),
    }


def setup(dt: float = DT):
    """The building, its chain properties, the record and the number of steps (40 s)."""
    b = building_20storey(0.4)
    gm = load_ground_motion(RECORD, scale=RECORD_SCALE)
    n_steps = int(round((gm.time_s[-1] + (gm.time_s[1] - gm.time_s[0])) / dt))
    return b, chain_properties(b.full), gm, n_steps


def _best_of(fn, repeats: int) -> tuple[float, np.ndarray]:
    best, out = np.inf, None
    for _ in range(repeats):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out


def step_costs(duration_s: float = 10.0, repeats: int = 3) -> dict[str, dict[str, float]]:
    """Microseconds per time step of vlab's integrator and of OpenSeesPy, same building and step.

    For each pair of :data:`PAIRS`, the first ``duration_s`` of the record
    at the 10 ms step, best of ``repeats``.  Raises ImportError/RuntimeError
    when OpenSeesPy cannot be imported.
    """
    b, chain, gm, _ = setup(DT)
    n_steps = int(round(duration_s / DT))
    a0 = np.linalg.solve(b.full.M, b.full.ground_force(gm(0.0)))
    out = {}
    for name, ops_cmd in PAIRS.items():
        tv, _ = _best_of(lambda name=name: vlab_run(name, b.full, gm, DT, n_steps), repeats)
        to, _ = _best_of(lambda c=ops_cmd: opensees_run(c, chain, gm, DT, n_steps, a0), repeats)
        out[name] = {"vlab_us_per_step": 1e6 * tv / n_steps,
                     "opensees_us_per_step": 1e6 * to / n_steps,
                     "opensees_integrator": " ".join(str(x) for x in ops_cmd),
                     "n_dof": b.full.n_dof, "steps": n_steps}
    return out


def main(argv: list[str] | None = None) -> None:
    """Print the side-by-side markdown table."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeats", type=int, default=3, help="timing runs, best kept (default 3)")
    p.add_argument("--dt", type=float, default=DT, help="time step (s), divides 0.01 (default)")
    args = p.parse_args(argv)
    b, chain, gm, n_steps = setup(args.dt)
    model = b.full
    a0 = np.linalg.solve(model.M, model.ground_force(gm(0.0)))
    print(f"20-storey building at 40 %, El Centro PEER x {RECORD_SCALE}, "
          f"dt = {args.dt * 1e3:g} ms, {n_steps} steps, best of {args.repeats}\n")
    print("| vlab integrator | OpenSees integrator | peak roof (mm): vlab / OpenSees | diff | "
          "RMS drift, all storeys (mm): vlab / OpenSees | worst storey diff | "
          "wall time (s): vlab / OpenSees |")
    print("|---|---|---|---|---|---|---|")
    for name, ops_cmd in PAIRS.items():
        tv, dv = _best_of(
            lambda name=name: vlab_run(name, model, gm, args.dt, n_steps), args.repeats
        )
        to, do = _best_of(
            lambda ops_cmd=ops_cmd: opensees_run(ops_cmd, chain, gm, args.dt, n_steps, a0),
            args.repeats,
        )
        mv, mo = metrics(dv), metrics(do)
        d_peak = mv["peak_roof_m"] / mo["peak_roof_m"] - 1.0
        d_rms = np.max(np.abs(mv["rms_drift_m"] / mo["rms_drift_m"] - 1.0))
        cmd = " ".join(str(x) for x in ops_cmd)
        peak = f"{mv['peak_roof_m'] * 1e3:.3f} / {mo['peak_roof_m'] * 1e3:.3f}"
        rms = f"{mv['rms_drift_all_m'] * 1e3:.4f} / {mo['rms_drift_all_m'] * 1e3:.4f}"
        print(f"| `{name}` | `{cmd}` | {peak} | {d_peak:.1e} | {rms} | {d_rms:.1e} "
              f"| {tv:.3f} / {to:.3f} |")


if __name__ == "__main__":
    main()
