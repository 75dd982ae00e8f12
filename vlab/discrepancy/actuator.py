"""The discrepancy workflow on the actuator alone (``discrepancy.twin = "actuator"``).

``vlab discrepancy --scenario discrepancy-actuator --measured FILE.csv --out DIR``
compares the logged command ``act1_com`` with the measured displacement
``act1_disp`` and load-cell force ``act1_force`` of an open-loop actuator
test (chapter 4 of the reference: delay, amplitude factor, seal friction,
valve saturation) and names what the twin
(:class:`~vlab.discrepancy.actuator_twin.ActuatorTwin`) is missing.

One round (greedy, at most ``max_effects`` rounds), with the gap, the
held-back segments and the penalised criterion of the three-carriage
workflow (:mod:`vlab.discrepancy.workflow`, ``J = N_eff ln(gap_val^2) +
p ln(N_eff)``):

1. replay the command through the twin from rest (0.1 ms MuJoCo step);
   stop with "no missing effect" when ``gap <= noise_gap``;
2. screen the physical candidates on the training segments: the
   ``command_delay`` by the first-order expansion ``r ~ -tau dy^/dt`` of
   both channels (no replay), ``command_gain`` by ``r ~ (g - 1) y^`` of
   both channels (no replay), ``coulomb_friction`` by one probe replay
   (``fc_N`` = the nominal seal Coulomb level) and the Gauss-Newton step
   on its sensitivity, ``valve_saturation`` by one probe replay at the
   measured piston speed's 99th percentile, when that is below 95 % of the
   twin's (a valve that saturates caps the speed);
   each gets the fraction of the residual energy it explains;
3. size the sensor candidates (delay, gain, offset of each channel) on
   the replay (:func:`vlab.discrepancy.candidates.sensor_candidates`, no
   replay needed); fit the best ``n_fit`` physical candidates that explain
   at least ``min_screen``, half of what the best physical one explains
   and 90 % of what the best sensor candidate explains (a physical
   candidate a sensor effect already beats is not worth its replays):
   ``scipy.optimize.minimize_scalar`` on a scale factor of the screening
   value, ``max_evaluations`` replays;
4. select on the held-back segments: the candidate with the largest fall
   of ``J`` is added if ``J`` falls and the held-back gap falls by at least
   ``min_improvement``;
5. from the second physical effect on, refine every physical parameter of
   the twin jointly (``least_squares``); re-size the sensor effects already
   found on the new replay (closed form); the effect is kept only if the
   full-record gap falls by ``min_improvement``.
"""

from __future__ import annotations

import json

import numpy as np
from scipy.optimize import least_squares, minimize_scalar
from scipy.signal import savgol_filter

from vlab.core.clocks import steps_per_period
from vlab.core.errors import ScenarioError
from vlab.discrepancy import localise
from vlab.discrepancy.actuator_twin import (
    ACT_COMMAND,
    ACT_OUTPUTS,
    PHYSICAL,
    PHYSICAL_KEYS,
    SENSOR_KEYS,
    ActuatorTwin,
    replay_actuator,
)
from vlab.discrepancy.candidates import sensor_candidates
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
    seg_gap,
    segments,
    settings_from_scenario,
)
from vlab.discrepancy.twin import SENSOR_EFFECTS, Effect

__all__ = ["ActuatorStrategy", "load_actuator_record", "model_toml", "run_actuator_workflow",
           "run_cli", "twin_from_scenario", "write_actuator_outputs"]

# ------------------------------------------------------------------ inputs
def twin_from_scenario(sc) -> ActuatorTwin:
    """The nominal :class:`ActuatorTwin` of a scenario (:meth:`ActuatorTwin.from_scenario`)."""
    return ActuatorTwin.from_scenario(sc)


def load_actuator_record(path) -> Measured:
    """Load and check an actuator CSV: ``t, act1_com, act1_disp, act1_force`` (SI).

    The checks of :func:`vlab.discrepancy.data.load_measured` (columns,
    numbers, NaN, uniform time, magnitudes), then: the record starts at
    rest (the replay starts from rest) and ``act1_disp`` has an RMS within
    x10 of the command's (a displacement logged in mm fails).
    """
    meas = load_measured(path, outputs={ACT_COMMAND: "m", "act1_force": "N"})
    c, x = meas.channels[ACT_COMMAND], meas.channels["act1_disp"]
    peak = float(np.max(np.abs(c)))
    if abs(c[0]) > 0.05 * peak + 1e-5:
        raise ScenarioError(f"column {ACT_COMMAND}", float(c[0]),
                            "the record must start at rest (command 0 at the first sample)")
    ratio = float(np.std(x) / max(np.std(c), 1e-12))
    if not 0.1 < ratio < 10.0:
        raise ScenarioError("column act1_disp", round(ratio, 4),
                            f"RMS is {ratio:.3g} x that of {ACT_COMMAND}: wrong units?")
    return meas


# --------------------------------------------------------------- the loop
def _residual(meas: Measured, sim: dict | None, noise: dict, mask: np.ndarray) -> np.ndarray:
    """Noise-normalised residuals of both channels on ``mask`` (the gap's terms)."""
    if sim is None:  # the twin tripped an interlock: a very bad fit
        return np.full(2 * int(mask.sum()), 1e3)
    n = max(1, int(mask.sum()))
    return np.concatenate([(meas.channels[c][mask] - sim[c][mask]) / noise[c]
                           for c in ACT_OUTPUTS]) / np.sqrt(len(ACT_OUTPUTS) * n)


def _fit(make, z0: np.ndarray, lo: np.ndarray, hi: np.ndarray, meas, noise, mask, timestep_s,
         budget: int):
    """Output-error fit of scale factors ``z``; ``make(z)`` is the trial twin.

    One factor: ``scipy.optimize.minimize_scalar`` (bounded Brent; the misfit
    of friction is kinked at its optimum, where a Gauss-Newton step stalls);
    several: ``scipy.optimize.least_squares`` (trust region, forward
    differences).  At most ``budget`` replays; returns ``(z, raw)`` of the
    best replay evaluated (``raw``: without the sensor effects).
    """
    cache: dict = {}

    def fun(z):
        key = tuple(np.round(np.atleast_1d(np.asarray(z, float)), 9))
        if key not in cache:
            trial = make(np.array(key))
            raw = replay_actuator(trial, meas, timestep_s=timestep_s, sensors=False)
            sim = None if raw is None else trial.apply_sensors(raw, meas.dt_s)
            cache[key] = (_residual(meas, sim, noise, mask), raw)
        return cache[key][0]

    z0 = np.clip(z0, lo + 1e-9, hi - 1e-9)
    fun(z0)
    if z0.size == 1:
        minimize_scalar(lambda z: float(fun([z]) @ fun([z])), bounds=(lo[0], hi[0]),
                        method="bounded", options={"xatol": 0.003,
                                                   "maxiter": max(2, budget - 1)})
    else:
        try:
            least_squares(fun, z0, bounds=(lo, hi), method="trf", diff_step=1e-2,
                          max_nfev=max(2, budget // (z0.size + 1)), xtol=1e-4, ftol=1e-5)
        except ValueError:  # a degenerate start on a bound: keep what was evaluated
            pass
    best = min(cache, key=lambda k: float(cache[k][0] @ cache[k][0]))
    return np.array(best), cache[best][1]


def _speed(meas: Measured) -> np.ndarray:
    win = max(5, int(round(0.011 / meas.dt_s)) | 1)
    return savgol_filter(meas.channels["act1_disp"], win, 3, deriv=1, delta=meas.dt_s)


def _screen(twin: ActuatorTwin, meas: Measured, sim: dict, noise: dict, train, ts: float,
            nominal_fc_N: float) -> list[dict]:
    """Start value and explained residual fraction of each physical candidate."""
    have = {e.effect for e in twin.effects}
    r = _residual(meas, sim, noise, train)
    rr = max(float(r @ r), 1e-30)
    out = []

    def linear(jac, name, base=0.0):
        jj = float(jac @ jac)
        if jj <= 0:
            return
        theta = float(jac @ r / jj)
        out.append({"effect": name, "start": base + theta,
                    "reduction": float((jac @ r) ** 2 / (jj * rr))})

    if "command_delay" not in have:  # r ~ -tau dy^/dt on both channels
        d = {c: -np.gradient(sim[c], meas.dt_s) for c in ACT_OUTPUTS}
        linear(_residual(meas, {c: meas.channels[c] - d[c] for c in d}, noise, train),
               "command_delay")
    if "command_gain" not in have:  # r ~ (g - 1) y^ on both channels (a near-linear loop)
        linear(_residual(meas, {c: meas.channels[c] - sim[c] for c in ACT_OUTPUTS}, noise, train),
               "command_gain", base=1.0)
    if "coulomb_friction" not in have:
        probe = max(nominal_fc_N, 20.0)
        s = replay_actuator(twin.with_effect(Effect("coulomb_friction", "act1", {"fc_N": probe})),
                            meas, timestep_s=ts)
        if s is not None:
            linear((_residual(meas, sim, noise, train) - _residual(meas, s, noise, train)) / probe,
                   "coulomb_friction")
    if "valve_saturation" not in have:  # only when the measured speed is capped
        v0 = float(np.quantile(np.abs(_speed(meas)), 0.99))
        v_twin = float(np.quantile(np.abs(_speed(Measured(meas.t_s, sim, meas.source))), 0.99))
        if v0 < 0.95 * v_twin and v0 < 0.95 * twin.no_load_velocity_m_s:
            s = replay_actuator(twin.with_effect(
                Effect("valve_saturation", "act1", {"v_max_m_s": v0})), meas, timestep_s=ts)
            if s is not None:
                rp = _residual(meas, s, noise, train)
                out.append({"effect": "valve_saturation", "start": v0,
                            "reduction": max(0.0, 1.0 - float(rp @ rp) / rr)})
    return sorted(out, key=lambda d: -d["reduction"])


def _fit_physical(twin: ActuatorTwin, cand: dict, meas, noise, train, settings: Settings):
    """Output-error fit of one screened physical candidate; returns ``(Effect, raw)``."""
    name = cand["effect"]
    part, key = PHYSICAL[name]
    x0 = cand["start"]
    # a bracket around the screening value (its sign kept: an output-error fit that
    # wanders far from it is compensating for something else)
    if name == "valve_saturation":
        lo, hi = 0.6, min(1.5, 0.99 * twin.no_load_velocity_m_s / x0)
    elif name == "command_gain":
        lo, hi = 0.8, 1.25
    else:
        lo, hi = 0.25, 3.0
        if name == "coulomb_friction" and x0 < 0:  # below the nominal level, not below zero
            hi = min(hi, float(twin._params()[0].seal_coulomb_N) / abs(x0))

    def effect(z):
        return Effect(name, part, {key: float(x0 * z[0])})

    z, raw = _fit(lambda z: twin.with_effect(effect(z)), np.array([1.0]), np.array([lo]),
                  np.array([hi]), meas, noise, train, settings.final_timestep_s,
                  settings.max_evaluations)
    return effect(z), raw


def _polish(twin: ActuatorTwin, meas, noise, mask, settings: Settings):
    """Refine every physical parameter of the twin jointly (``least_squares``);
    returns ``(twin, raw)``, ``raw`` None when there is nothing to refine."""
    phys = [i for i, e in enumerate(twin.effects) if e.effect in PHYSICAL]
    if len(phys) < 2:
        return twin, None
    x0 = np.array([twin.effects[i].parameters[PHYSICAL[twin.effects[i].effect][1]]
                   for i in phys])

    def make(z):
        effs = list(twin.effects)
        for i, zi, xi in zip(phys, z, x0, strict=True):
            e = effs[i]
            effs[i] = Effect(e.effect, e.where, {PHYSICAL[e.effect][1]: float(zi * xi)})
        return twin.replaced(effs)

    n = len(phys)
    # three times the single-fit budget per parameter: two coupled effects (a saturating
    # valve lags like a delay) lie on a narrow valley that the trust region must follow
    z, raw = _fit(make, np.ones(n), np.full(n, 0.5), np.full(n, 2.0), meas, noise, mask,
                  settings.final_timestep_s, 3 * settings.max_evaluations * n)
    return make(z), raw


def _resize_sensors(twin: ActuatorTwin, raw: dict, meas: Measured, noise: dict, mask):
    """Re-size each sensor effect of the twin on the replay ``raw`` with the others
    applied (closed form, :func:`~vlab.discrepancy.candidates.sensor_candidates`), so a
    gain or delay found before a physical effect re-balances against it."""
    effs = list(twin.effects)
    for i, e in enumerate(effs):
        if e.effect not in SENSOR_EFFECTS:
            continue
        others = twin.replaced([x for j, x in enumerate(effs) if j != i])
        base = others.apply_sensors(raw, meas.dt_s)
        for c in sensor_candidates({e.where: meas.channels[e.where]}, {e.where: base[e.where]},
                                   meas.dt_s, noise, mask):
            if c.effect == e.effect:
                effs[i] = c
    new = twin.replaced(effs)
    return new, new.apply_sensors(raw, meas.dt_s)


def _state_map(meas: Measured, sim: dict, noise: dict) -> dict:
    """Residual concentration (mean r^2 in the state / overall) near zero and at top speed."""
    r2 = sum(((meas.channels[c] - sim[c]) / noise[c]) ** 2 for c in sim)
    mean = float(np.mean(r2)) or 1.0
    v = _speed(meas)
    f = meas.channels["act1_force"]
    out = {}
    for name, mask in (("near_zero_velocity.act1", np.abs(v) < 0.1 * np.std(v)),
                       ("high_velocity.act1", np.abs(v) > np.quantile(np.abs(v), 0.9)),
                       ("large_force.act1", np.abs(f) > np.quantile(np.abs(f), 0.9))):
        out[name] = float(np.mean(r2[mask]) / mean) if mask.sum() > 10 else float("nan")
    return out


class ActuatorStrategy:
    """The actuator twin's plug into :func:`~vlab.discrepancy.driver.drive`.

    Screening by first-order expansions and probe replays (:func:`_screen`), sensor
    entries sized in closed form, bounded scalar fits of the physical candidates
    worth their replays, the joint refinement of every physical effect and the
    re-sizing of the sensor effects found (module docstring).
    """

    label = None
    nominal, noun, full_gap = "nominal twin", "candidate", "gap"

    def __init__(self, meas: Measured, settings: Settings):
        self.meas, self.settings = meas, settings

    def start(self, twin: ActuatorTwin) -> tuple[dict, dict]:
        meas, ts = self.meas, self.settings.final_timestep_s
        self.noise = {c: estimate_noise(meas.channels[c], meas.dt_s) for c in ACT_OUTPUTS}
        raw = replay_actuator(twin, meas, timestep_s=ts, sensors=False)
        if raw is None:
            raise ScenarioError("--scenario", "actuator twin", "the nominal twin trips an "
                                "interlock on this record")
        sim = twin.apply_sensors(raw, meas.dt_s)
        ratio = float(np.std(meas.channels["act1_force"]) / max(np.std(sim["act1_force"]), 1e-9))
        if not 0.1 < ratio < 10.0:
            raise ScenarioError("column act1_force", round(ratio, 4), f"RMS is {ratio:.3g} x "
                                "that of the nominal twin's force: wrong units?")
        self.raw, self.nominal_fc = raw, float(twin._params()[0].seal_coulomb_N)
        self.train, self.val = segments(meas.n, meas.dt_s)
        return self.noise, sim

    def n_added(self, twin: ActuatorTwin, result: Result) -> int:
        return len(twin.effects)

    def propose(self, twin: ActuatorTwin, sim: dict, gap: float) -> Proposal:
        meas, noise, settings, train = self.meas, self.noise, self.settings, self.train
        g0 = seg_gap(meas.channels, sim, noise, self.val)
        c0 = criterion(g0, int(self.val.sum()), meas.dt_s, 0)
        have = {(e.effect, e.where) for e in twin.effects}
        ranked = _screen(twin, meas, sim, noise, train, settings.final_timestep_s,
                         self.nominal_fc)
        rnd = Round(gap, (float(meas.t_s[0]), float(meas.t_s[-1])),
                    [{"candidate": Effect(d["effect"], PHYSICAL[d["effect"]][0]),
                      "reduction": d["reduction"]} for d in ranked], [])
        sensors = []
        r_base = _residual(meas, sim, noise, train)
        for eff in sensor_candidates(meas.channels, sim, meas.dt_s, noise, train):
            if eff.where in ACT_OUTPUTS and (eff.effect, eff.where) not in have:
                s = ActuatorTwin({}, [eff]).apply_sensors(sim, meas.dt_s)
                r_s = _residual(meas, s, noise, train)
                sensors.append((eff, s, 1.0 - float(r_s @ r_s) / max(float(r_base @ r_base),
                                                                      1e-30)))
        best_sensor = max([red for _, _, red in sensors], default=0.0)
        floor = max(settings.min_screen, 0.9 * best_sensor,
                    0.5 * ranked[0]["reduction"] if ranked else 1.0)
        trials = []
        for d in [d for d in ranked if d["reduction"] >= floor][:settings.n_fit]:
            eff, r_new = _fit_physical(twin, d, meas, noise, train, settings)
            if r_new is not None:
                trials.append(Trial([eff], twin.with_effect(eff).apply_sensors(r_new, meas.dt_s),
                                    1, d["reduction"], c0, g0, r_new))
        trials += [Trial([eff], s, 1, None, c0, g0, self.raw) for eff, s, _ in sensors]
        return Proposal(rnd, trials, meas.channels, self.val, g0)

    def polish(self, twin: ActuatorTwin, best: Trial) -> Accepted:
        meas, noise, train = self.meas, self.noise, self.train
        (eff,), s_new, raw_new = best.effects, best.sim, best.extra
        trial = twin.with_effect(eff)
        if eff.effect in PHYSICAL:
            polished, r_pol = _polish(trial, meas, noise, train | self.val, self.settings)
            if r_pol is not None:
                trial, raw_new = polished, r_pol
                s_new = trial.apply_sensors(raw_new, meas.dt_s)
        resized, s_res = _resize_sensors(trial, raw_new, meas, noise, train)
        if seg_gap(meas.channels, s_res, noise, train) < seg_gap(meas.channels, s_new, noise,
                                                                 train):
            trial, s_new = resized, s_res
        return Accepted(trial, s_new, localise.gap(meas, s_new, noise), [eff], raw_new)

    def rejected(self, rnd: Round, acc: Accepted) -> None:
        pass

    def record(self, result: Result, rnd: Round, acc: Accepted, say) -> None:
        (eff,), self.raw = acc.chosen, acc.extra
        final = {(e.effect, e.where): e for e in acc.twin.effects}
        for r in result.rounds:  # earlier effects re-balanced by the joint refinement
            if r.chosen is not None:
                r.chosen = final.get((r.chosen.effect, r.chosen.where), r.chosen)
        rnd.chosen, rnd.gap_after, rnd.sim_after = final[(eff.effect, eff.where)], acc.gap, acc.sim
        say(f"added {eff.effect} at {eff.where} {rnd.chosen.parameters}: "
            f"gap {rnd.gap_before:.3f} -> {acc.gap:.3f}")

    def finish(self, result: Result, say) -> None:
        meas, noise, twin = self.meas, self.noise, result.twin
        s0, sim = result.sim_before, result.sim_after
        if result.gap_after <= self.settings.noise_gap and not twin.effects:
            say("residual at the noise level: no missing effect")
        result.effects = list(twin.effects)
        result.maps = localise.maps(meas, s0, sim, noise, _state_map(meas, s0, noise))


def run_actuator_workflow(meas: Measured, twin: ActuatorTwin, settings: Settings | None = None,
                          log=None) -> Result:
    """The greedy discrepancy loop on an actuator record (module docstring).

    Parameters
    ----------
    meas : Measured
        Record from :func:`load_actuator_record` (or a synthetic one).
    twin : ActuatorTwin
    settings : Settings
        ``max_effects``, ``noise_gap``, ``min_improvement``, ``final_timestep_s``
        (the replay step), ``n_fit``, ``max_evaluations``, ``min_screen``.
    log : callable, optional

    Returns
    -------
    Result
        With ``twin`` the updated :class:`ActuatorTwin`.
    """
    settings = settings or Settings()
    return drive(ActuatorStrategy(meas, settings), meas, twin, settings, log)


# ----------------------------------------------------------------- outputs
def model_toml(twin: ActuatorTwin, scenario_values: dict, result: Result) -> str:
    """The updated twin as a scenario file (loadable with ``--scenario``).

    Seal friction goes into ``actuator.seal_coulomb_N`` / ``seal_static_N``;
    the command delay and valve limit into ``discrepancy.actuator.*``; the
    sensor effects into ``discrepancy.sensor.<channel>.*``.
    """
    from vlab.discrepancy.report import scenario_toml

    values = {k: v for k, v in scenario_values.items()
              if not (k.startswith("discrepancy.sensor.") and k.split(".")[2] in ACT_OUTPUTS)
              and k not in PHYSICAL_KEYS.values()}
    ap = twin._params()[0]
    for e in twin.effects:
        if e.effect in SENSOR_EFFECTS:
            p = SENSOR_KEYS[e.effect]
            values[f"discrepancy.sensor.{e.where}.{p}"] = float(e.parameters[p])
        elif e.effect == "coulomb_friction":
            fc = e.parameters["fc_N"]
            values["actuator.seal_coulomb_N"] = float(max(ap.seal_coulomb_N + fc, 0.0))
            values["actuator.seal_static_N"] = float(max(ap.seal_static_N + fc,
                                                         values["actuator.seal_coulomb_N"]))
        else:
            values[PHYSICAL_KEYS[e.effect]] = float(e.parameters[PHYSICAL[e.effect][1]])
    return scenario_toml(values, scenario_values, len(result.effects), twin.effects,
                         "actuator twin")


def write_actuator_outputs(out_dir, meas: Measured, result: Result, scenario_values: dict) -> dict:
    """Render in memory, then write ``findings.json``, ``report.html``, ``model.toml``."""
    from vlab.discrepancy.report import render_report, write_texts

    findings = result.findings()
    texts = {"findings.json": json.dumps(findings, indent=1, default=float) + "\n",
             "model.toml": model_toml(result.twin, scenario_values, result),
             "report.html": render_report(meas, result)}
    write_texts(out_dir, texts)
    return findings


def run_cli(sc, twin: ActuatorTwin, measured_path, out_dir, max_effects, log) -> dict:
    """``vlab discrepancy`` for ``discrepancy.twin = "actuator"``: run, write, return findings."""
    settings = settings_from_scenario(sc, max_effects)
    steps_per_period(2e-4, settings.final_timestep_s, key="discrepancy.final_timestep_ms",
                     value=settings.final_timestep_s * 1e3,
                     reason="must divide the 0.2 ms controller period (0.1, 0.05, ...)")
    meas = load_actuator_record(measured_path)
    result = run_actuator_workflow(meas, twin, settings, log=log)
    return write_actuator_outputs(out_dir, meas, result, sc.values)
