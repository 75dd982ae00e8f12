"""The discrepancy workflow on the two-storey column rig (docs/discrepancy.md, chapter 7).

``vlab discrepancy --scenario discrepancy-column --measured FILE.csv --out DIR``
with ``discrepancy.twin = "column"`` in the scenario lands in :func:`run_cli`.

Input: CSV ``t, act1_disp, act2_disp, act1_force, act2_force`` (SI, 1 kHz,
``#`` comments) -- the two floor-beam displacements the actuators imposed and
the two load cells.  The replay prescribes the displacements to the twin
(:func:`vlab.discrepancy.column_twin.replay`), so the compared forces are the
specimen's stiffness / yield map, the way section 7.4 of the reference thesis
read the storey stiffnesses (702 / 693 N/mm) and first yield (~8 kN, 340 MPa)
off the load-displacement loops of Figure 7.8.

One round (repeated while the gap is above ``noise_gap``, at most
``max_effects`` times):

1. replay, gap (:func:`vlab.discrepancy.localise.gap`, 1 = sensor noise);
2. **screen** -- every physical entry of the vocabulary
   (:data:`~vlab.discrepancy.column_twin.PHYSICAL`: stiffness change,
   connection flexibility, yield per storey, bearing friction at beam 2) is
   perturbed once; the replay difference is its sensitivity column, and the
   linear least-squares step on the noise-normalised training residual gives
   its start value and the fraction of the residual it explains;
3. **fit** -- the best ``n_fit`` entries explaining at least ``min_screen``
   by output error, ``scipy.optimize.least_squares`` (trust region,
   forward-difference Jacobian, at most ``max_evaluations`` replays) on the
   training segments (alternate 0.5 s after a 0.5 s burn-in); the sensor
   entries (gain, offset, delay of each load cell) are sized on the replay
   (:func:`vlab.discrepancy.candidates.sensor_candidates`);
4. **select** -- ``J = N_eff ln(gap_val^2) + p ln(N_eff)`` on the held-back
   segments (the criterion of :mod:`vlab.discrepancy.workflow`); the largest
   fall of J is added when J falls and the held-back gap falls by
   ``min_improvement``, and the full-record gap must fall too.  Entries whose
   J is within :data:`AMBIGUOUS_DJ` of the chosen one are listed as
   ``indistinguishable_from`` (in the linear range a connection flexibility
   and an EI change of the same storey are one pattern).
"""

from __future__ import annotations

import json
import math

import numpy as np
from scipy.optimize import least_squares

from vlab.core.errors import ScenarioError
from vlab.discrepancy import localise
from vlab.discrepancy.candidates import sensor_candidates
from vlab.discrepancy.column_twin import COMPARED, PHYSICAL, ColumnTwin, replay
from vlab.discrepancy.data import Measured, estimate_noise, load_measured
from vlab.discrepancy.driver import (
    Accepted,
    Proposal,
    Result,
    Round,
    Settings,
    Trial,
    criterion,
    drive,
    residual_vector,
    seg_gap,
    segments,
    settings_from_scenario,
)

__all__ = ["AMBIGUOUS_DJ", "OUTPUTS", "ColumnResult", "ColumnStrategy", "load_column",
           "run_cli", "run_column_workflow"]

#: Compared and input channels besides ``act1_disp`` and their units.
OUTPUTS = {"act2_disp": "m", "act1_force": "N", "act2_force": "N"}
#: Criterion difference below which two fitted entries count as indistinguishable.
AMBIGUOUS_DJ = 10.0


def load_column(path, twin: ColumnTwin) -> Measured:
    """Load and validate a column-rig CSV.

    The checks of :func:`vlab.discrepancy.data.load_measured` (columns present
    and numeric, finite, time strictly increasing and uniform, magnitudes),
    then by physics: each load cell's RMS within x10 of the twin's linear
    ``K x`` at the beams (``[[k1 + k2, -k2], [-k2, k2]]``, section 7.2.4),
    which catches kN or mm logs.

    Raises
    ------
    ScenarioError
        Naming the column.
    """
    meas = load_measured(path, outputs=OUTPUTS)
    cfg = twin.config()
    k1, k2 = (cfg.elastic_storey_stiffness_N_m(s) for s in (0, 1))
    x1, x2 = meas.channels["act1_disp"], meas.channels["act2_disp"]
    lin = {"act1_force": (k1 + k2) * x1 - k2 * x2, "act2_force": k2 * (x2 - x1)}
    for ch, f_lin in lin.items():
        y = meas.channels[ch]
        ratio = float(np.std(y) / max(np.std(f_lin), 1e-9))
        if not 0.1 < ratio < 10.0:
            raise ScenarioError(f"column {ch}", round(ratio, 4),
                                f"RMS is {ratio:.3g} x that of the twin's K x (N, m): "
                                "wrong units?")
    return meas


#: The column workflow's result is the common one (kept under its old name).
ColumnResult = Result


class _Budget(Exception):
    """Replay budget of one fit spent."""


def _to_z(name: str, value: float) -> float:
    """Fitted coordinate of an entry: the value, or the compliance 1e6 / kc (rad/MN.m)."""
    if name == "connection_flexibility":
        return 0.0 if not math.isfinite(value) else 1e6 / value
    return float(value)


def _from_z(name: str, z: float) -> float:
    if name == "connection_flexibility":
        return 1e6 / max(z, 1e-6)
    return float(z)


def _z_bounds(name: str) -> tuple[float, float]:
    lo, hi = PHYSICAL[name][2]
    return (1e6 / hi, 1e6 / lo) if name == "connection_flexibility" else (lo, hi)


def _z_step(name: str, z: float) -> float:
    """Perturbation of the screening replay (a few % of stiffness, 15 % of yield, 20 N)."""
    return {"stiffness_change": -0.05, "connection_flexibility": 0.1,
            "yield": -0.15 * z, "coulomb_friction": 20.0}[name]


class _Problem:
    """Replays of one record against one twin, cached, on the train/held-back split."""

    def __init__(self, meas: Measured, noise: dict, timestep_s: float):
        self.meas, self.noise, self.timestep_s = meas, noise, timestep_s
        self.train, self.val = segments(meas.n, meas.dt_s)
        self.seg = {c: meas.channels[c] for c in COMPARED}
        self.n_replays = 0

    def sim(self, twin: ColumnTwin) -> dict:
        self.n_replays += 1
        return replay(twin, self.meas, timestep_s=self.timestep_s)

    def resid(self, sim: dict, mask=None) -> np.ndarray:
        return residual_vector(self.seg, sim, self.noise, self.train if mask is None else mask)

    def val_gap(self, sim: dict) -> float:
        return seg_gap(self.seg, sim, self.noise, self.val)

    def crit(self, g_val: float, p: int) -> float:
        return criterion(g_val, int(self.val.sum()), self.meas.dt_s, p)


def _screen(prob: _Problem, twin: ColumnTwin, sim0: dict, have: set) -> list[dict]:
    """One perturbed replay per physical entry; linear least-squares start and reduction."""
    r0 = prob.resid(sim0)
    out = []
    for name, (parts, _, _) in PHYSICAL.items():
        for where in parts:
            if (name, where) in have:
                continue
            z0 = _to_z(name, twin.nominal_value(name, where))
            dz = _z_step(name, z0)
            s = prob.sim(twin.with_effect(twin.effect(name, where, _from_z(name, z0 + dz))))
            jac = (r0 - prob.resid(s)) / dz  # d(residual)/dz, sign: residual falls along +jac
            jj = float(jac @ jac)
            if jj <= 0:
                continue
            step = float(jac @ r0) / jj
            lo, hi = _z_bounds(name)
            out.append({"effect": name, "where": where, "z0": z0,
                        "z_start": float(np.clip(z0 + step, lo, hi)),
                        "reduction": float((jac @ r0) ** 2 / (jj * max(r0 @ r0, 1e-30)))})
    return sorted(out, key=lambda d: -d["reduction"])


def _fit(prob: _Problem, twin: ColumnTwin, cand: dict, budget: int):
    """Output-error fit of one entry's parameter (``least_squares`` on the training residual)."""
    name, where = cand["effect"], cand["where"]
    cache: dict = {}

    def fun(z):
        key = round(float(z[0]), 9)
        if key not in cache:
            if len(cache) >= budget:
                raise _Budget
            tw = twin.with_effect(twin.effect(name, where, _from_z(name, key)))
            s = prob.sim(tw)
            cache[key] = (prob.resid(s), s, tw)
        return cache[key][0]

    lo, hi = _z_bounds(name)
    z_start = float(np.clip(cand["z_start"], lo + 1e-9 * abs(hi - lo), hi))
    try:
        least_squares(fun, [z_start], bounds=([lo], [hi]), method="trf", diff_step=2e-3,
                      xtol=1e-4, ftol=1e-6)
    except _Budget:
        pass
    best = min(cache, key=lambda k: float(cache[k][0] @ cache[k][0]))
    _, s, tw = cache[best]
    return tw.effects[-1], s, tw


class ColumnStrategy:
    """The column twin's plug into :func:`~vlab.discrepancy.driver.drive`.

    One perturbed replay per physical entry (:func:`_screen`), output-error fits of
    the best ``n_fit`` (:func:`_fit`), the load-cell sensor entries in closed form;
    entries within :data:`AMBIGUOUS_DJ` of the chosen one are reported as
    ``indistinguishable_from`` (module docstring).
    """

    label, nominal, noun, full_gap = "column", "nominal column twin", "entry", "gap"

    def __init__(self, meas: Measured, settings: Settings, timestep_s: float):
        self.meas, self.settings, self.timestep_s = meas, settings, timestep_s

    def start(self, twin: ColumnTwin) -> tuple[dict, dict]:
        meas = self.meas
        self.noise = {c: estimate_noise(meas.channels[c], meas.dt_s) for c in COMPARED}
        self.prob = _Problem(meas, self.noise, self.timestep_s)
        return self.noise, self.prob.sim(twin)

    def n_added(self, twin: ColumnTwin, result: Result) -> int:
        return sum(r.chosen is not None for r in result.rounds)

    def propose(self, twin: ColumnTwin, sim: dict, gap: float) -> Proposal:
        prob, settings, dt = self.prob, self.settings, self.meas.dt_s
        have = {(e.effect, e.where) for e in twin.effects}
        g_val0 = prob.val_gap(sim)
        crit0 = prob.crit(g_val0, 0)
        ranked = _screen(prob, twin, sim, have)
        rnd = Round(gap, (float(self.meas.t_s[0]), float(self.meas.t_s[-1])), ranked, [])
        self.trials = []
        for cand in [d for d in ranked if d["reduction"] >= settings.min_screen][:settings.n_fit]:
            eff, s, tw = _fit(prob, twin, cand, settings.max_evaluations)
            self.trials.append(Trial([eff], s, 1, cand["reduction"], crit0, g_val0, tw))
        for eff in sensor_candidates(prob.seg, sim, dt, self.noise, prob.train):
            if (eff.effect, eff.where) not in have:
                self.trials.append(Trial([eff], ColumnTwin({}, [eff]).apply_sensors(sim, dt), 1,
                                         None, crit0, g_val0, twin.with_effect(eff)))
        return Proposal(rnd, self.trials, prob.seg, prob.val, g_val0)

    def polish(self, twin: ColumnTwin, best: Trial) -> Accepted:
        (eff,), tw = best.effects, best.extra
        s_full = best.sim if eff.effect.startswith("sensor_") else self.prob.sim(tw)
        self.best = best
        return Accepted(tw, s_full, localise.gap(self.meas, s_full, self.noise), [eff])

    def rejected(self, rnd: Round, acc: Accepted) -> None:
        pass

    def record(self, result: Result, rnd: Round, acc: Accepted, say) -> None:
        (eff,), dj = acc.chosen, self.best.dj
        scored = sorted(self.trials, key=lambda t: t.dj)
        rnd.chosen, rnd.gap_after = eff, acc.gap
        rnd.indistinguishable_from = [
            f"{t.effects[0].effect} at {t.effects[0].where}" for t in scored[1:]
            if t.dj - dj < AMBIGUOUS_DJ
            and (t.effects[0].effect, t.effects[0].where) != (eff.effect, eff.where)]
        say(f"added {eff.effect} at {eff.where} {eff.parameters}: gap {rnd.gap_before:.3f} -> "
            f"{acc.gap:.3f}")

    def finish(self, result: Result, say) -> None:
        result.effects = [r.chosen for r in result.rounds if r.chosen is not None]
        if result.gap_after <= self.settings.noise_gap:
            say("residual at the noise level" + ("" if result.effects else ": no missing effect"))
        result.n_replays = self.prob.n_replays


def run_column_workflow(meas: Measured, twin: ColumnTwin, settings: Settings | None = None,
                        log=None, timestep_s: float = 1e-4) -> Result:
    """Run the greedy discrepancy loop on a validated column record (module docstring).

    Parameters
    ----------
    meas : Measured
        From :func:`load_column`.
    twin : ColumnTwin
        Nominal twin of the scenario.
    settings : Settings
        ``max_effects``, ``noise_gap``, ``min_improvement``, ``n_fit``,
        ``max_evaluations`` (replays per fit), ``min_screen`` are used.
    log : callable, optional
        One-line progress messages.
    timestep_s : float
        MuJoCo step of every replay (the column rig needs 0.1 ms or less).

    Returns
    -------
    Result
        With ``n_replays``, and ``label = "column"`` (the findings' ``"twin"``).
    """
    settings = settings or Settings()
    return drive(ColumnStrategy(meas, settings, timestep_s), meas, twin, settings, log)


def _timestep(sc) -> float:
    dt_ms = sc.get("rig.timestep_ms", 0.1)
    if not 0 < dt_ms <= 0.1:
        raise ScenarioError("rig.timestep_ms", dt_ms, "the column twin needs (0, 0.1] ms")
    return float(dt_ms) * 1e-3


def run_cli(sc, twin: ColumnTwin, measured_path, out_dir, max_effects, log) -> dict:
    """``vlab discrepancy`` on a column scenario: run, write the three files, return findings.

    Everything (findings, report, model) is rendered in memory first and
    written at the end (temporary file, then rename), so bad input or a
    failure never leaves half a result folder.
    """
    from vlab.discrepancy.column_report import model_toml, render_report
    from vlab.discrepancy.report import write_texts

    settings = settings_from_scenario(sc, max_effects)
    timestep_s = _timestep(sc)
    meas = load_column(measured_path, twin)
    result = run_column_workflow(meas, twin, settings, log=log, timestep_s=timestep_s)
    findings = result.findings()
    texts = {"findings.json": json.dumps(findings, indent=1, default=float) + "\n",
             "model.toml": model_toml(result, sc.values),
             "report.html": render_report(meas, result)}
    write_texts(out_dir, texts)
    return findings

