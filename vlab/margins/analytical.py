"""Analytical stability margins of a scenario's linearised loop.

From the main-step map of :mod:`vlab.margins.loop`:

* the spectral radius and the mode that goes unstable (:func:`loop_mode`);
* the critical value of any numeric scenario key -- the delay estimate
  ``compensation.delay_ms``, the main step ``main_step_ms``, a physical
  stiffness or mass (as a ratio, :mod:`vlab.margins.keys`) -- by bisection
  on ``rho - 1`` (:func:`analytical_edge`);
* the critical delay mismatch, compensated minus actual delay, by bisection
  on the transfer system's delay (:func:`critical_delay_mismatch`);
* gain and phase margins of the loop broken at the measured force
  (:func:`loop_margins`, python-control's ``stability_margins`` on the
  open-loop main-step model).

Stability means ``rho(A) <= 1`` for the closed loop's main-step map; a
mode is reported with its frequency aliased into the main-step band.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass

import numpy as np

from vlab.margins.keys import margin_key
from vlab.margins.loop import LinearLoop, Mode, linear_loop
from vlab.scenarios import load_scenario

__all__ = ["AnalyticalEdge", "analytical_edge", "bisect_edge", "critical_delay_mismatch",
           "loop_margins", "loop_mode", "yielded_overrides"]


@dataclass(frozen=True)
class AnalyticalEdge:
    """The predicted stability edge of one scenario key.

    Attributes
    ----------
    critical : float or None
        Value of the key (in the key's own unit; a ratio for list keys) at
        which the spectral radius of the linear loop crosses 1; ``None``
        when there is no edge in the range or the loop cannot be linearised.
    stable_side : str or None
        ``"below"`` or ``"above"``: the side of ``critical`` that is stable.
    frequency_hz : float or None
        Frequency of the mode that goes unstable at the edge (with no edge
        and unstable everywhere: of the dominant mode at the low end).
    rho_lo, rho_hi : float or None
        Spectral radius at the two ends of the range.
    reason : str or None
        Why ``critical`` is ``None``.
    """

    critical: float | None
    stable_side: str | None = None
    frequency_hz: float | None = None
    rho_lo: float | None = None
    rho_hi: float | None = None
    reason: str | None = None

    def to_dict(self) -> dict:
        """JSON-ready dictionary."""
        return asdict(self)


def loop_mode(scenario: str, overrides: Sequence[str] = (), **loop_kw) -> Mode:
    """Dominant mode of the linearised loop of ``scenario`` (see :func:`linear_loop`)."""
    return linear_loop(scenario, overrides, **loop_kw).mode()


def bisect_edge(rho: Callable[[float], Mode], lo: float, hi: float, tol: float,
                snap: Callable[[float], float] = float, *, scan: int = 6,
                near: float | None = None) -> AnalyticalEdge:
    """Scan, then bisection on ``rho(x) - 1`` over ``[lo, hi]`` down to ``tol``.

    ``rho(x)`` returns the dominant :class:`Mode` at ``x``; ``snap`` maps a
    trial value onto the admissible ones (whole sub-steps for a main step).
    The range is first sampled at ``scan + 1`` points; of the brackets where
    the verdict changes, the one nearest ``near`` (the scenario's own value;
    default the low end) is bisected -- a loop can have an edge on either
    side of its working point (under- and over-compensation).  The edge is
    the midpoint of the last bracket; its frequency is that of the unstable
    end.
    """
    xs = sorted({snap(lo + (hi - lo) * k / scan) for k in range(scan + 1)})
    modes = [rho(x) for x in xs]
    base = dict(rho_lo=modes[0].rho, rho_hi=modes[-1].rho)
    flips = [k for k in range(len(xs) - 1) if (modes[k].rho > 1.0) != (modes[k + 1].rho > 1.0)]
    if not flips:
        if modes[0].rho > 1.0:
            return AnalyticalEdge(None, frequency_hz=modes[0].frequency_hz,
                                  reason="unstable at every point of the range", **base)
        return AnalyticalEdge(None, reason="stable at every point of the range", **base)
    ref = xs[0] if near is None else near
    k = min(flips, key=lambda f: abs(0.5 * (xs[f] + xs[f + 1]) - ref))
    a, b, ma, mb = xs[k], xs[k + 1], modes[k], modes[k + 1]
    ua = ma.rho > 1.0
    while abs(b - a) > tol:
        mid = snap(0.5 * (a + b))
        if mid in (a, b):
            break
        mm = rho(mid)
        if (mm.rho > 1.0) == ua:
            a, ma = mid, mm
        else:
            b, mb = mid, mm
    note = None if len(flips) == 1 else f"{len(flips)} edges in the range; the one nearest {ref:g}"
    return AnalyticalEdge(0.5 * (a + b), stable_side="above" if ua else "below",
                          frequency_hz=(ma if ua else mb).frequency_hz, reason=note, **base)


def analytical_edge(scenario: str, key: str, lo: float, hi: float, *,
                    overrides: Sequence[str] = (), tol: float | None = None,
                    scan: int = 6, **loop_kw) -> AnalyticalEdge:
    """Predicted edge of ``key`` in ``[lo, hi]`` for ``scenario`` (with ``--set`` overrides).

    Parameters
    ----------
    scenario : str
        Scenario name or path.
    key : str
        Numeric scenario key (list keys as a ratio, :mod:`vlab.margins.keys`).
    lo, hi : float
        Range, in the key's unit.
    overrides : sequence of str
        Further ``key=value`` overrides.
    tol : float, optional
        Bracket width to stop at (default 0.2 % of the range; one sub-step
        for ``main_step_ms``).
    scan : int
        Intervals of the first scan of the range (see :func:`bisect_edge`).
    **loop_kw
        ``transfer``, ``delay_s``, ``amplitude`` of :func:`linear_loop`.  For a
        MuJoCo plant the transfer system is identified once, for the
        scenario as given, and reused over the range (unless the key is a
        plant key: ``rig.``, ``actuator.``, ``controller.``).

    Returns
    -------
    AnalyticalEdge
        ``critical = None`` with the reason when the loop cannot be
        linearised (e.g. an outer loop) or has no edge in the range.
    """
    mk = margin_key(scenario, key, lo, hi, overrides)
    tol = (hi - lo) * 2e-3 if tol is None else float(tol)
    base = list(overrides)
    try:
        band: list[float] = []  # the identified band (Hz) of a MuJoCo plant's transfer model
        loop_kw = _frozen_transfer(scenario, base, key, loop_kw, band)

        def rho(x: float) -> Mode:
            loop = linear_loop(scenario, [*base, mk.override(x)], **loop_kw)
            band[:] = loop.notes.get("identified", {}).get("band_hz") or band
            return loop.mode()

        near = None if mk.ratio or mk.base is None else float(mk.base)  # unset: no own value
        edge = bisect_edge(rho, lo, hi, tol, mk.snap, scan=scan,
                           near=near if lo <= (near or lo) <= hi else None)
        return _out_of_band(edge, band)
    except NotImplementedError as exc:
        return AnalyticalEdge(None, reason=f"no linear model: {exc}")


#: a mode this many times above the identified band's top is outside the transfer model
OUT_OF_BAND_FACTOR = 3.0


def _out_of_band(edge: AnalyticalEdge, band_hz: list[float]) -> AnalyticalEdge:
    """``edge`` with a warning when its unstable mode lies far above the identified band.

    The identified transfer model (pure delay and amplitude factor, or the
    rational fit) holds over the band it was fitted on.  A pure delay passes
    every frequency at full gain, where the actuator and its valve filter
    the high ones, so a mode well above the band (a high-order predictor
    extrapolating many main steps, Eq. 5.1, excites the main-step Nyquist
    frequency) is the model's, not the rig's.
    """
    f = edge.frequency_hz
    if not band_hz or f is None or f <= OUT_OF_BAND_FACTOR * float(band_hz[1]):
        return edge
    why = (f"the unstable mode ({f:.0f} Hz) lies far above the band the transfer system was "
           f"identified over ({band_hz[0]:g}-{band_hz[1]:g} Hz): the prediction does not hold "
           "there (a pure delay passes it at full gain; the actuator filters it)")
    return AnalyticalEdge(edge.critical, edge.stable_side, edge.frequency_hz, edge.rho_lo,
                          edge.rho_hi, f"{edge.reason}; {why}" if edge.reason else why)


_PLANT_PREFIXES = ("rig.", "actuator.", "controller.", "plant")


def _frozen_transfer(scenario: str, overrides: list[str], key: str, loop_kw: dict,
                     band: list | None = None) -> dict:
    """Identify a MuJoCo plant's transfer system once, unless the swept key changes it.

    ``band`` (a list) receives the identified band (Hz).
    """
    if loop_kw.get("transfer", "delay") not in ("delay", "identified"):
        return loop_kw
    if key.startswith(_PLANT_PREFIXES):
        return loop_kw
    probe = linear_loop(scenario, overrides, **loop_kw)
    if probe.experiment.plant_name != "mujoco":
        return loop_kw
    if loop_kw.get("transfer", "delay") == "identified":
        return {**loop_kw, "transfer": probe.transfer}
    fit = probe.notes.get("identified", {})
    if band is not None:
        band[:] = fit.get("band_hz") or []
    delay, amp = loop_kw.get("delay_s"), loop_kw.get("amplitude")
    if delay is None:
        delay = np.asarray(fit.get("delay_s"), float)
    if amp is None:
        amp = np.asarray(fit.get("amplitude"), float)
    return {**loop_kw, "delay_s": delay, "amplitude": amp}


def yielded_overrides(scenario: str, overrides: Sequence[str] = ()) -> list[str] | None:
    """Overrides that put a yielding numerical model at its post-yield tangent stiffness.

    The linear loop takes the initial stiffness.  A bilinear spring that
    yields (section 6.4) continues at ``delta k``; an explicit scheme whose
    highest mode is unstable at ``k`` may still be bounded at ``delta k``
    (the growing mode yields the springs, which lowers its frequency), so
    the measured edge of a yielding model lies between the two predictions.
    For the emulated MDOF chains (``numerical.spring_N_mm`` and
    ``numerical.hardening_ratio``); ``None`` for other models.
    """
    sc = load_scenario(scenario, list(overrides))
    v = sc.values
    if not v.get("numerical.nonlinear", False) or "numerical.spring_N_mm" not in v:
        return None
    delta = float(sc.get("numerical.hardening_ratio"))
    return [*overrides, f"numerical.spring_N_mm={float(v['numerical.spring_N_mm']) * delta!r}"]


def critical_delay_mismatch(scenario: str, overrides: Sequence[str] = (), *,
                            amplitude: float = 1.0, span_s: float = 0.01,
                            tol_s: float = 1e-5,
                            sides: Sequence[str] = ("under", "over")) -> dict[str, AnalyticalEdge]:
    """The delay mismatches (compensated minus actual, s) at which the loop turns unstable.

    The compensation is the scenario's (its delay estimate ``delta``); the
    transfer system a pure delay ``tau`` with ``amplitude`` (section 2.3.1
    of the reference).  From matched compensation ``tau = delta`` the
    actual delay is moved up to ``delta + span_s`` (under-compensation:
    the negative damping of an uncompensated delay, Horiuchi et al. 1996)
    and down to ``max(delta - span_s, 0)`` (over-compensation).

    ``sides`` selects ``"under"`` and/or ``"over"``.

    Returns
    -------
    dict
        ``"under"`` and ``"over"``: :class:`AnalyticalEdge` whose ``critical``
        is ``delta - tau`` at the edge (s; negative for under-compensation).
    """
    delta = 1e-3 * float(load_scenario(scenario, list(overrides)).get("compensation.delay_ms"))

    def rho(tau: float) -> Mode:
        return linear_loop(scenario, overrides, delay_s=tau, amplitude=amplitude).mode()

    out = {}
    brackets = {"under": (delta, delta + span_s), "over": (max(delta - span_s, 0.0), delta)}
    for side in sides:
        lo, hi = brackets[side]
        if hi <= lo:
            out[side] = AnalyticalEdge(None, reason="no room below a zero estimate")
            continue
        e = bisect_edge(rho, lo, hi, tol_s, near=delta)
        if e.critical is None:
            out[side] = e
            continue
        flip = {"below": "above", "above": "below"}[e.stable_side]
        out[side] = AnalyticalEdge(delta - e.critical, stable_side=flip,
                                   frequency_hz=e.frequency_hz, rho_lo=e.rho_hi,
                                   rho_hi=e.rho_lo, reason=e.reason)
    return out


def loop_margins(loop: LinearLoop) -> dict:
    """Gain and phase margins of the loop broken at the force into the integrator.

    The open loop ``G`` (force in -> force measured over one main step,
    :func:`vlab.hybrid.linearise.main_step_map`) closes with positive unit
    feedback; python-control's ``stability_margins`` is applied to
    ``L = -G`` (negative-feedback convention).  One interface DOF only.

    Returns
    -------
    dict
        ``gain_margin`` (factor), ``phase_margin_deg``, ``phase_crossover_hz``,
        ``gain_crossover_hz``, ``delay_margin_s`` (phase margin over the
        gain-crossover frequency), ``open_loop_stable``; or ``reason``.
    """
    import control

    try:
        ol = loop.open
    except NotImplementedError as exc:
        return {"reason": str(exc)}
    if ol.B.shape[1] != 1:
        return {"reason": f"{ol.B.shape[1]} interface DOFs: margins are given for one"}
    sys = control.ss(ol.A, ol.B, -ol.C, ol.D, ol.dt_s)
    # on the frequency response (a high-order model's polynomials overflow), up to Nyquist
    omega = np.linspace(1e-3, 1.0, 4000) * math.pi / ol.dt_s
    frd = control.frd(sys, omega)
    gm, pm, _sm, wpc, wgc, _wms = control.stability_margins(frd)
    to_hz = 1.0 / (2 * math.pi)
    finite = [math.isfinite(v) for v in (gm, pm, wpc, wgc)]
    delay = math.radians(pm) / wgc if finite[1] and finite[3] and wgc > 0 else None
    return {"gain_margin": float(gm) if finite[0] else None,
            "phase_margin_deg": float(pm) if finite[1] else None,
            "phase_crossover_hz": float(wpc) * to_hz if finite[2] else None,
            "gain_crossover_hz": float(wgc) * to_hz if finite[3] else None,
            "delay_margin_s": delay,
            "open_loop_stable": bool(np.max(np.abs(np.linalg.eigvals(ol.A))) <= 1.0)}

