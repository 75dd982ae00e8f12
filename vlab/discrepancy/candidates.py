"""Candidate effects: their force patterns, screening and parameter fits.

Each physical candidate (the vocabulary of docs/discrepancy.md) is a pattern in the four
missing-force signals of :func:`vlab.discrepancy.localise.missing_forces`
(load cell, carriage 1..3), linear in one amplitude and, for the
non-smooth effects, a nonlinear parameter scanned on a grid:

=================== ========= ==================================================
effect              where     extra force (carriage) / extra tension (spring)
=================== ========= ==================================================
coulomb_friction    carriage  ``-fc sign(v)`` (bearing friction, section 3.2.5)
viscous_damping     carriage  ``-dc v``
mass_change         carriage  ``-dm a``
gap                 carriage  ``-k max(s x - g, 0) s`` (dead zone, section 5.3.3)
stiffness_change    spring    ``dk e``
hardening_spring    spring    ``k3 e^3``
backlash            spring    ``-k clip(e, -b/2, b/2)``
hysteresis          spring    Jenkins element ``kh (e - z)``, ``z`` a play of half-width fy/kh
=================== ========= ==================================================

Screening sizes every candidate by linear least squares together with the
effects already in the twin; the best few are then fitted by replaying the
record through the MuJoCo twin (output error, ``scipy.optimize``).
Sensor candidates (delay, gain, offset of one channel) act on the output
and are sized on the replay residual directly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize_scalar

from vlab.discrepancy.twin import CARRIAGES, SPRINGS, Effect

__all__ = ["Candidate", "physical_candidates", "screen", "sensor_candidates"]


@dataclass
class Candidate:
    """A candidate effect at one component.

    Attributes
    ----------
    effect, where : str
    nl_grid : ndarray or None
        Grid of the nonlinear parameter (gap g, backlash b, yield
        displacement fy/kh, m), ``None`` for a purely linear effect.
    side : float
        Gap side (+1 closes moving +x, -1 moving -x).
    """

    effect: str
    where: str
    nl_grid: np.ndarray | None = None
    side: float = 1.0

    @property
    def n_parameters(self) -> int:
        """Number of fitted parameters."""
        return 1 if self.nl_grid is None else 2

    def pattern(self, mf: dict, nl: float | None) -> np.ndarray:
        """Unit-amplitude extra force ``[4, n]`` (rows: load cell, carriage1..3), N."""
        n = mf["F"].shape[1]
        out = np.zeros((4, n))
        if self.where in CARRIAGES:
            i = CARRIAGES.index(self.where) + 1
            x, v, a = mf["x"][i], mf["v"][i], mf["a"][i]
            if self.effect == "coulomb_friction":
                out[i] = -np.tanh(v / 1e-3)
            elif self.effect == "viscous_damping":
                out[i] = -v
            elif self.effect == "mass_change":
                out[i] = -a
            elif self.effect == "gap":
                out[i] = -self.side * np.maximum(self.side * x - nl, 0.0)
            return out
        j = SPRINGS.index(self.where)
        e = mf["e"][j]
        if self.effect == "stiffness_change":
            dt = e
        elif self.effect == "hardening_spring":
            dt = e ** 3
        elif self.effect == "backlash":
            dt = -mf["k"][j] * np.clip(e, -nl / 2, nl / 2)
        else:  # hysteresis: play operator of half-width nl
            z = np.empty_like(e)
            zi = e[0]
            for t, et in enumerate(e):
                zi = min(max(zi, et - nl), et + nl)
                z[t] = zi
            dt = e - z
        if j == 0:
            out[0] -= dt
            out[1] -= dt
        else:
            out[j] += dt
            if j + 1 <= 3:
                out[j + 1] -= dt
        return out

    def to_effect(self, amplitude: float, nl: float | None, k_spring_N_m: float = 0.0) -> Effect:
        """The :class:`~vlab.discrepancy.twin.Effect` for a fitted amplitude (and grid value)."""
        name = {"coulomb_friction": "fc_N", "viscous_damping": "dc_N_s_m",
                "mass_change": "dm_kg", "stiffness_change": "dk_N_m",
                "hardening_spring": "k3_N_m3"}
        if self.effect in name:
            return Effect(self.effect, self.where, {name[self.effect]: amplitude})
        if self.effect == "gap":
            return Effect("gap", self.where, {"gap_m": nl, "k_N_m": amplitude,
                                              "side": self.side})
        if self.effect == "backlash":
            return Effect("backlash", self.where, {"backlash_m": nl})
        return Effect("hysteresis", self.where, {"k_N_m": amplitude, "fy_N": amplitude * nl})

    def from_effect(self, eff: Effect) -> tuple[float, float | None]:
        """Amplitude and grid value of an effect of this kind (inverse of :meth:`to_effect`)."""
        p = eff.parameters
        if self.effect == "gap":
            return p["k_N_m"], p["gap_m"]
        if self.effect == "backlash":
            return 1.0, p["backlash_m"]
        if self.effect == "hysteresis":
            return p["k_N_m"], p["fy_N"] / p["k_N_m"]
        return next(iter(p.values())), None


#: Effects whose amplitude must be positive to be physical.
_POSITIVE = {"coulomb_friction", "gap", "hardening_spring", "backlash", "hysteresis"}


def physical_candidates(mf: dict) -> list[Candidate]:
    """Every physical vocabulary entry at every component, grids from the measured motion."""
    out = []
    for i, c in enumerate(CARRIAGES, start=1):
        xmax = float(np.max(np.abs(mf["x"][i])))
        for eff in ("coulomb_friction", "viscous_damping", "mass_change"):
            out.append(Candidate(eff, c))
        for side in (1.0, -1.0):
            out.append(Candidate("gap", c, np.linspace(0.0, 0.9 * xmax, 19), side))
    for j, s in enumerate(SPRINGS):
        emax = float(np.max(np.abs(mf["e"][j])))
        for eff in ("stiffness_change", "hardening_spring"):
            out.append(Candidate(eff, s))
        out.append(Candidate("backlash", s, np.linspace(0.05, 1.0, 20) * emax))
        out.append(Candidate("hysteresis", s, np.geomspace(0.01, 0.5, 12) * emax))
    return out


def screen(mf: dict, accepted: list[tuple[Candidate, float | None]],
           candidates: list[Candidate]) -> list[dict]:
    """Rank candidates by the missing-force variance they explain.

    Linear least squares of the missing forces on the patterns of the
    accepted effects (their grid values fixed) plus one candidate (each
    grid value tried).  Returns one entry per candidate with a physical
    sign: ``{"candidate", "amplitude", "nl", "reduction"}`` (fraction of the
    remaining missing-force energy explained), best first.
    """
    trim = mf["trim"]
    f = mf["F"][:, trim:-trim].ravel()
    base = [c.pattern(mf, nl)[:, trim:-trim].ravel() for c, nl in accepted]

    def sse(cols):
        if not cols:
            return float(f @ f), np.zeros(0)
        a = np.column_stack(cols)
        coef, *_ = np.linalg.lstsq(a, f, rcond=None)
        r = f - a @ coef
        return float(r @ r), coef

    sse0, _ = sse(base)
    out = []
    for cand in candidates:
        best = None
        for nl in (cand.nl_grid if cand.nl_grid is not None else [None]):
            p = cand.pattern(mf, nl)[:, trim:-trim].ravel()
            if not np.any(p):
                continue
            s, coef = sse([*base, p])
            amp = float(coef[-1])
            if cand.effect in _POSITIVE and amp <= 0:
                continue
            if best is None or s < best[0]:
                best = (s, amp, nl)
        if best is not None and cand.nl_grid is not None and len(cand.nl_grid) > 2:
            best = _refine_nl(cand, mf, trim, base, sse, best)
        if best is not None:
            out.append({"candidate": cand, "amplitude": best[1], "nl": best[2],
                        "reduction": 1.0 - best[0] / sse0})
    out.sort(key=lambda d: -d["reduction"])
    return out


def _refine_nl(cand: Candidate, mf: dict, trim: int, base: list, sse, best: tuple) -> tuple:
    """Refine the grid value of the nonlinear parameter between its grid neighbours
    (``scipy.optimize.minimize_scalar``, bounded) on the same least-squares misfit."""
    grid = np.asarray(cand.nl_grid, float)
    k = int(np.argmin(np.abs(grid - best[2])))
    lo, hi = grid[max(0, k - 1)], grid[min(grid.size - 1, k + 1)]

    def misfit(nl):
        p = cand.pattern(mf, nl)[:, trim:-trim].ravel()
        if not np.any(p):
            return 2.0 * big
        s, coef = sse([*base, p])
        if cand.effect in _POSITIVE and coef[-1] <= 0:
            return 2.0 * big
        return s

    big = sse(base)[0]

    res = minimize_scalar(misfit, bounds=(lo, hi), method="bounded",
                          options={"xatol": 1e-3 * max(hi - lo, 1e-12), "maxiter": 20})
    if res.fun >= best[0]:
        return best
    p = cand.pattern(mf, float(res.x))[:, trim:-trim].ravel()
    s, coef = sse([*base, p])
    return (s, float(coef[-1]), float(res.x))


def _best_delay(y: np.ndarray, yh: np.ndarray, dt_s: float, train: np.ndarray,
                tau0: float) -> float:
    """Sensor delay minimising the training residual of ``y ~ y^(t - tau)``
    (``scipy.optimize.minimize_scalar``, bounded around the first-order estimate)."""
    n = np.arange(y.size, dtype=float)

    def sse(tau):
        r = (y - np.interp(n - tau / dt_s, n, yh))[train]
        return float(r @ r)

    span = max(3.0 * abs(tau0), 5.0 * dt_s)
    res = minimize_scalar(sse, bounds=(tau0 - span, tau0 + span), method="bounded",
                          options={"xatol": 1e-3 * dt_s})
    return float(res.x) if res.fun <= sse(tau0) else tau0


def sensor_candidates(meas_seg: dict, sim_seg: dict, dt_s: float, noise: dict,
                      train: np.ndarray) -> list[Effect]:
    """Delay, gain and offset of each output channel sized on the replay residual.

    On the training samples: gain ``g = <y, y^>/<y^, y^>``, offset
    ``o = mean(y - y^)``, delay from the first-order expansion
    ``y - y^ ~ -tau dy^/dt`` (``numpy`` least squares), the delay then refined
    on the exact shifted residual.
    """
    out = []
    for ch, yh in sim_seg.items():
        y = meas_seg[ch]
        yt, yht = y[train], yh[train]
        g = float(yt @ yht / max(yht @ yht, 1e-30))
        out.append(Effect("sensor_gain", ch, {"gain": g}))
        out.append(Effect("sensor_offset", ch, {"offset": float(np.mean(yt - yht))}))
        d = np.gradient(yh, dt_s)[train]
        tau = float(-(yt - yht) @ d / max(d @ d, 1e-30))
        tau = _best_delay(y, yh, dt_s, train, tau)
        out.append(Effect("sensor_delay", ch, {"delay_s": tau}))
    return out
