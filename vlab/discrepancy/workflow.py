"""The model-discrepancy workflow (docs/discrepancy.md): find, name, add, show the gap shrink.

The three-carriage twin's strategy (:class:`CarriageStrategy`) for the loop of
:func:`vlab.discrepancy.driver.drive`, which runs the rounds, the selection
and the stopping rule.

One round (repeated greedily, at most ``max_effects`` times):

1. replay the record through the twin (prescribed actuator 1 displacement)
   and compute the gap (:func:`vlab.discrepancy.localise.gap`); stop with
   "no missing effect" when ``gap <= noise_gap`` (the residual is at the
   sensor-noise level);
2. localise: missing forces per component, residual maps in time,
   frequency and state;
3. screen every physical candidate on the missing forces (least squares
   together with the effects already in the twin, the nonlinear parameter
   refined between grid points); keep the best few that explain at least
   ``min_screen`` of the remaining missing-force energy, and form one
   two-effect candidate: the best one plus the best partner screened
   together with it (a combination of two missing effects, which a single
   output-error fit would confound);
4. fit each kept candidate (and the pair) by output error on a replay
   window (the one with the largest residual, started from the measured
   state): ``scipy.optimize.least_squares`` on the noise-normalised
   residuals of the training segments (alternate 0.5 s segments), the
   amplitudes kept within a factor of the equation-error estimate; size
   the sensor candidates (delay, gain, offset per channel) on the
   full-record replay;
5. select with the penalised criterion on the held-back segments,
   ``J = N_eff ln(gap_val^2) + p ln(N_eff)`` with ``N_eff`` the number of
   independent residual samples (two per period of the 25 Hz analysis
   band) and ``p`` the number of parameters; the candidate with the lowest
   ``J`` change from its baseline is added when ``J`` falls and the
   held-back gap falls by at least ``min_improvement``;
6. polish every physical parameter of the twin jointly at the final MuJoCo
   step (least squares on the window), and keep the result when the
   full-record gap shrinks by ``min_improvement`` too; else stop.

This is how sections 3.2.5 and 5.3.3 of the reference thesis found the
bearing Coulomb term and the gapped-spring dead zone, made systematic.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import least_squares

from vlab.discrepancy import localise
from vlab.discrepancy.candidates import (
    Candidate,
    physical_candidates,
    screen,
    sensor_candidates,
)
from vlab.discrepancy.data import Measured, estimate_noise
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
from vlab.discrepancy.twin import Effect, Twin, replay

__all__ = ["CarriageStrategy", "Round", "Settings", "Result", "run_cli", "run_workflow",
           "settings_from_scenario"]


def _window(meas: Measured, sim: dict, noise: dict, length_s: float) -> tuple[int, int]:
    """Sample range of length ``length_s`` holding the largest residual energy."""
    r2 = sum(((meas.channels[c] - sim[c]) / noise[c]) ** 2 for c in sim)
    w = min(meas.n, int(round(length_s / meas.dt_s)))
    csum = np.concatenate([[0.0], np.cumsum(r2)])
    energy = csum[w:] - csum[:-w]
    start = int(np.argmax(energy[::50]) * 50)
    return start, start + w



#: Physical parameters that must stay positive.
_POSITIVE_PARAMS = {"fc_N", "k3_N_m3", "backlash_m", "fy_N"}


def _least_squares_fit(make, x0: np.ndarray, lower: np.ndarray, upper: np.ndarray, twin: Twin,
                       meas: Measured, win, noise, mask, timestep_s: float, budget: int):
    """Output-error fit of scale factors ``z`` (start 1) by ``scipy.optimize.least_squares``.

    ``make(z)`` gives the list of effects added to ``twin``; the residual is
    the noise-normalised replay error on ``mask`` of the window (Gauss-Newton
    / trust region with a forward-difference Jacobian; ``budget`` replays in
    all).  Returns ``(z_best, gap_best, sim_best)`` over every replay made.
    """
    a, b = win
    seg = {c: meas.channels[c][a:b] for c in noise}
    cache: dict = {}

    def fun(z):
        key = tuple(np.round(np.asarray(z, float), 9))
        if key not in cache:
            tw = twin
            for e in make(np.asarray(z, float)):
                tw = tw.with_effect(e)
            sim = replay(tw, meas, a, b, timestep_s=timestep_s)
            r = residual_vector(seg, sim, noise, mask)
            cache[key] = (r, sim)
        return cache[key][0]

    n = x0.size
    fun(x0)
    try:
        least_squares(fun, x0, bounds=(lower, upper), method="trf", diff_step=5e-3,
                      x_scale=1.0, max_nfev=max(2, budget // (n + 1)), xtol=1e-4, ftol=1e-5)
    except ValueError:  # a degenerate start on a bound: keep what was evaluated
        pass
    best = min(cache, key=lambda k: float(cache[k][0] @ cache[k][0]))
    r, sim = cache[best]
    return np.array(best), float(np.sqrt(r @ r)), sim


def _parameterise(cand: Candidate, amp0: float, nl0, meas: Measured):
    """Scale-factor parameterisation of one candidate around its screening estimate.

    Returns ``(effect, x0, lower, upper)``: ``effect(z)`` is the
    :class:`Effect` for scale factors ``z`` (amplitude, then grid value; a gap
    at zero travel is scaled in absolute metres).  Amplitudes keep the sign
    of the screening estimate, between 0.05 and 4-5 times it: the output-error
    fit must stay consistent with the equation-error estimate.
    """
    nl_abs = nl0 is not None and nl0 <= 0
    nl_ref = max(1e-4, 0.2 * float(np.max(np.abs(meas.channels["c1_disp"])))) if nl_abs else nl0

    def effect(z):
        if cand.effect == "backlash":
            return cand.to_effect(1.0, nl0 * float(z[0]))
        amp = amp0 * float(z[0])
        nl = None if nl0 is None else (nl_ref * float(z[1]) if nl_abs else nl0 * float(z[1]))
        if cand.effect == "hysteresis" and nl is not None:
            nl = max(nl, 1e-3 * nl0)
        return cand.to_effect(amp, nl)

    if cand.effect == "backlash":
        return effect, np.array([1.0]), np.array([0.05]), np.array([4.0])
    lo_amp = 0.05
    if nl0 is None:
        return effect, np.array([1.0]), np.array([lo_amp]), np.array([4.0])
    x0 = np.array([1.0, 1e-3 if nl_abs else 1.0])
    return (effect, x0, np.array([lo_amp, 0.0 if nl_abs else 0.02]),
            np.array([5.0, 4.0 if nl_abs else 3.0]))


def _fit_physical(cands: list, twin: Twin, meas: Measured, win, noise, train,
                  settings: Settings):
    """Output-error fit of one candidate, or of two together, on the replay window.

    ``cands`` holds ``(Candidate, amplitude, grid value)`` from the screening;
    their scale factors are fitted on the training segments
    (:func:`_least_squares_fit`).  Returns ``(effects, sim)``.
    """
    parts = [_parameterise(c, amp, nl, meas) for c, amp, nl in cands]
    sizes = np.cumsum([0] + [p[1].size for p in parts])

    def make(z):
        return [p[0](z[sizes[i]:sizes[i + 1]]) for i, p in enumerate(parts)]

    x0, lo, hi = (np.concatenate([p[k] for p in parts]) for k in (1, 2, 3))
    z, _, sim = _least_squares_fit(make, x0, lo, hi, twin, meas, win, noise, train,
                                   settings.fit_timestep_s,
                                   settings.max_evaluations * len(cands))
    return make(z), sim


def _polish(new_effects: list, twin: Twin, meas: Measured, win, noise,
            settings: Settings) -> tuple[Twin, list]:
    """Refine the parameters of every physical effect of the twin together with the
    chosen one at the final MuJoCo step (least squares on the samples ``win``
    after a 0.5 s burn-in), removing the bias of the coarse fit step and letting
    effects added earlier re-balance against the new ones.  The workflow passes
    the whole record, replayed from rest: a window starting mid-record starts
    from a state estimated from noisy data, and that transient biased sharp
    effects (a 1.5 mm stop came out 1 % short, gap 3.6 instead of 1.1).  Returns the refined base
    twin (earlier effects) and the refined new effects."""
    effects = [*twin.effects, *new_effects]
    phys = [i for i, e in enumerate(effects) if not e.effect.startswith("sensor_")]
    keys = [(i, k) for i in phys for k in effects[i].parameters if k != "side"]
    if settings.polish_evaluations < 2 or not keys:
        return twin, list(new_effects)
    x0v = np.array([effects[i].parameters[k] for i, k in keys], float)
    ref = np.where(x0v != 0, x0v, 1.0)

    def make(z):
        out = [Effect(e.effect, e.where, dict(e.parameters)) for e in effects]
        for (i, k), zi, r in zip(keys, z, ref, strict=True):
            v = float(zi * r)
            out[i].parameters[k] = max(v, 1e-9) if k in _POSITIVE_PARAMS or (
                out[i].effect in ("gap", "hysteresis")) else v
        return out

    mask = np.ones(win[1] - win[0], dtype=bool)
    mask[:int(round(0.5 / meas.dt_s))] = False
    base = Twin(dict(twin.base), [])
    n = len(keys)
    lo = np.array([0.5 if effects[i].effect != "gap" or k != "gap_m" else 0.0 for i, k in keys])
    z, _, _ = _least_squares_fit(make, np.ones(n), np.minimum(lo, 0.99), np.full(n, 2.0), base,
                                 meas, win, noise, mask, settings.final_timestep_s,
                                 settings.polish_evaluations * max(1, n // 2))
    new = make(z)
    k = len(twin.effects)
    return Twin(dict(twin.base), new[:k]), new[k:]


def _pair(mf: dict, accepted: list, cands: list, fit: list, settings: Settings):
    """A two-effect candidate: the best screened effect and the best one screened
    together with it (the combination of two missing effects), when the partner
    explains at least ``min_screen`` of what the first leaves.  Returns
    ``([(Candidate, amplitude, grid value)] * 2, reduction)`` or ``None``."""
    if not fit:
        return None
    first = fit[0]
    c1 = first["candidate"]
    rest = [c for c in cands if (c.effect, c.where) != (c1.effect, c1.where)]
    cond = screen(mf, [*accepted, (c1, first["nl"])], rest)
    if not cond or cond[0]["reduction"] < settings.min_screen:
        return None
    joint = screen(mf, [*accepted, (cond[0]["candidate"], cond[0]["nl"])], [c1])
    if not joint:
        return None
    d2 = cond[0]
    total = 1.0 - (1.0 - first["reduction"]) * (1.0 - d2["reduction"])
    return ([(c1, joint[0]["amplitude"], joint[0]["nl"]),
             (d2["candidate"], d2["amplitude"], d2["nl"])], total)


class CarriageStrategy:
    """The three-carriage rig's plug into :func:`~vlab.discrepancy.driver.drive`.

    Screening on the missing forces (equation error, :mod:`~vlab.discrepancy.candidates`),
    output-error fits on the replay window with the largest residual (one candidate,
    and the best pair), sensor entries sized on the full-record replay, and the
    joint polish of every physical effect on the whole record (module docstring).
    """

    label = None
    nominal, noun, full_gap = "nominal twin", "candidate", "full-record gap"

    def __init__(self, meas: Measured, settings: Settings):
        self.meas, self.settings = meas, settings

    def start(self, twin: Twin) -> tuple[dict, dict]:
        meas = self.meas
        self.noise = {c: estimate_noise(meas.channels[c], meas.dt_s) for c in meas.channels
                      if c != "act1_disp"}
        return self.noise, replay(twin, meas, timestep_s=self.settings.final_timestep_s)

    def n_added(self, twin: Twin, result: Result) -> int:
        return len(twin.effects)

    def propose(self, twin: Twin, sim: dict, gap: float) -> Proposal:
        meas, noise, settings = self.meas, self.noise, self.settings
        win = _window(meas, sim, noise, settings.fit_window_s)
        a, b = win
        seg = {c: meas.channels[c][a:b] for c in noise}
        train, val = segments(b - a, meas.dt_s)
        base = replay(twin, meas, a, b, timestep_s=settings.fit_timestep_s)
        g_val0 = seg_gap(seg, base, noise, val)
        crit0 = criterion(g_val0, int(val.sum()), meas.dt_s, 0)
        ranked, trials = self._physical(twin, win, train, crit0, g_val0)
        rnd = Round(gap, (float(meas.t_s[a]), float(meas.t_s[b - 1])), ranked[:8], [])
        # sensor effects act after the replay: size them on the full record's replay
        # (started at rest, so no initial-state transient), against its own baseline
        full = {c: sim[c][a:b] for c in sim}
        g_full0 = seg_gap(seg, full, noise, val)
        crit_full0 = criterion(g_full0, int(val.sum()), meas.dt_s, 0)
        have = {(e.effect, e.where) for e in twin.effects}
        for eff in sensor_candidates(seg, full, meas.dt_s, noise, train):
            if (eff.effect, eff.where) not in have:
                trials.append(Trial([eff], twin.with_effect(eff).apply_sensors(full, meas.dt_s),
                                    1, None, crit_full0, g_full0))
        return Proposal(rnd, trials, seg, val, g_val0)

    def _physical(self, twin: Twin, win, train, crit0: float, g_val0: float):
        """Screen the physical vocabulary on the missing forces; fit the best few and the
        pair on the window.  Returns ``(ranked screening, trials)``."""
        meas, noise, settings = self.meas, self.noise, self.settings
        mf = localise.missing_forces(meas, twin)
        have = {(e.effect, e.where) for e in twin.effects}
        cands = [c for c in physical_candidates(mf) if (c.effect, c.where) not in have]
        accepted = []
        for e in twin.effects:
            for c in physical_candidates(mf):
                if (c.effect, c.where) == (e.effect, e.where) and (
                        c.effect != "gap" or c.side == e.parameters.get("side", 1.0)):
                    accepted.append((c, c.from_effect(e)[1]))
        ranked = screen(mf, accepted, cands)
        trials = []
        fit = [d for d in ranked if d["reduction"] >= settings.min_screen][:settings.n_fit]
        for d in fit:
            cand = d["candidate"]
            effs, s = _fit_physical([(cand, d["amplitude"], d["nl"])], twin, meas, win, noise,
                                    train, settings)
            trials.append(Trial(effs, s, cand.n_parameters, d["reduction"], crit0, g_val0))
        pair = _pair(mf, accepted, cands, fit, settings) if (
            len(twin.effects) + 2 <= settings.max_effects) else None
        if pair is not None:
            effs, s = _fit_physical(pair[0], twin, meas, win, noise, train, settings)
            trials.append(Trial(effs, s, sum(c.n_parameters for c, _, _ in pair[0]), pair[1],
                                crit0, g_val0))
        return ranked, trials

    def polish(self, twin: Twin, best: Trial) -> Accepted:
        meas = self.meas
        polished_twin, chosen = _polish(best.effects, twin, meas, (0, meas.n), self.noise,
                                        self.settings)
        trial = polished_twin
        for e in chosen:
            trial = trial.with_effect(e)
        sim = replay(trial, meas, timestep_s=self.settings.final_timestep_s)
        return Accepted(trial, sim, localise.gap(meas, sim, self.noise), chosen, polished_twin)

    def rejected(self, rnd: Round, acc: Accepted) -> None:
        rnd.tried.insert(0, {"effects": [e.as_dict() for e in acc.chosen],
                             "rejected_full_gap": acc.gap})

    def record(self, result: Result, rnd: Round, acc: Accepted, say) -> None:
        chosen = acc.chosen
        if len(chosen) == 2:  # a pair: report the first alone, then the second
            first = replay(acc.extra.with_effect(chosen[0]), self.meas,
                           timestep_s=self.settings.final_timestep_s)
            g_first = localise.gap(self.meas, first, self.noise)
            rnd.chosen, rnd.gap_after, rnd.sim_after = chosen[0], g_first, first
            rnd = Round(g_first, rnd.window_s, [], [])
            result.rounds.append(rnd)
        final = {(e.effect, e.where): e for e in acc.twin.effects}
        for r in result.rounds:  # earlier effects were re-balanced by the joint polish
            if r.chosen is not None:
                r.chosen = final.get((r.chosen.effect, r.chosen.where), r.chosen)
        rnd.chosen, rnd.gap_after, rnd.sim_after = chosen[-1], acc.gap, acc.sim
        say(f"added {acc.names} {[e.parameters for e in chosen]}: "
            f"gap {result.rounds[-len(chosen)].gap_before:.3f} -> {acc.gap:.3f}")

    def finish(self, result: Result, say) -> None:
        meas, noise, twin = self.meas, self.noise, result.twin
        sim0, sim = result.sim_before, result.sim_after
        if result.gap_after <= self.settings.noise_gap:
            say("residual at the noise level" + (": no missing effect" if not twin.effects
                                                 else ""))
        result.effects = list(twin.effects)
        result.maps = localise.maps(meas, sim0, sim, noise,
                                    localise.state_map(meas, sim0, noise, twin))


def run_workflow(meas: Measured, twin: Twin, settings: Settings | None = None,
                 log=None) -> Result:
    """Run the greedy discrepancy loop on a validated record.

    Parameters
    ----------
    meas : Measured
    twin : Twin
        Nominal twin of the scenario.
    settings : Settings
    log : callable, optional
        Called with one-line progress messages.

    Returns
    -------
    Result
    """
    settings = settings or Settings()
    return drive(CarriageStrategy(meas, settings), meas, twin, settings, log)


def run_cli(sc, twin: Twin, measured_path, out_dir, max_effects, log) -> dict:
    """``vlab discrepancy`` on the three-carriage twin: run, write the three files, return
    the findings."""
    from vlab.discrepancy.data import load_measured
    from vlab.discrepancy.report import write_outputs

    settings = settings_from_scenario(sc, max_effects)
    meas = load_measured(measured_path, nominal_k0_N_m=twin.nominal("springs_N_m")[0])
    result = run_workflow(meas, twin, settings, log=log)
    return write_outputs(out_dir, meas, result, sc.values)
