"""Measured stability margins: the edge of a scenario key found on full simulated runs.

The analytical edge (:mod:`vlab.margins.analytical`) is a prediction from
the linearised loop; this module *measures* it, as a laboratory would, by
running the whole test -- MuJoCo rig, modelled servo-hydraulics, friction,
interlocks, delay compensation of chapter 5 of the reference thesis
(Oxford, multi-axis real-time substructure testing) -- at values of one
numeric key and bisecting on the verdict.

Definition of *unstable* (:data:`UNSTABLE`), one verdict per run:

1. **aborted** -- the primary verdict: the run ended ``status = "aborted"``
   (a modelled interlock -- stroke, force, velocity -- or the divergence
   detection of the executive tripped), or its ``summary.json`` says
   ``stable = false``.  Its edge is ``critical``.
2. **beyond the error bound** -- the run completed but its Eq. (5.10)
   ``rms_crit`` (largest over the interface actuators, percent) exceeds
   ``crit_bound`` (:data:`DEFAULT_CRIT_BOUND_PCT`), or the run aborted.
   Its edge is ``critical_error``; it lies on the stable side of
   ``critical`` or at it (an aborted run is beyond the bound too).

Search (section 5.3's comparison of schemes turned into a search): both
ends of the range are run; when their verdicts differ the bracket is cut
by *k-section* -- ``k`` equally spaced interior points per round, ``k`` the
cluster's workers (shared between the two edges while both are open), run
in parallel on :class:`vlab.runs.sweep.Sweep` -- until it is narrower than
``tol``; ``critical`` is the middle of the last
bracket ``(last stable value, first unstable value)``.  Verdicts are assumed monotone
in the key; the first change seen from the stable end is kept and
``non_monotone`` says when a later run changed back.  Equal verdicts at
both ends: no edge in the range (``critical = None`` and a message).
The run folders are written without their ``report.html`` (``vlab report
DIR`` writes it): drawing it costs more than a short run.

:func:`stability_map` runs a grid of two keys and gives each row's edge
along the first key.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from vlab.core.errors import ScenarioError
from vlab.margins.keys import NON_PHYSICAL, MarginKey, margin_key
from vlab.runs.sweep import Job, Sweep, folder_name

__all__ = [
    "DEFAULT_CRIT_BOUND_PCT",
    "NON_PHYSICAL",
    "UNSTABLE",
    "MeasuredEdge",
    "RunPoint",
    "StabilityMap",
    "check_param",
    "default_tol",
    "measure_edge",
    "parse_range",
    "run_point",
    "stability_map",
]

#: Eq. (5.10) rms criterion (percent) beyond which a completed run counts as
#: unstable for ``critical_error``.  Well-compensated runs of the reference's
#: Tables 5.1-5.10 sit near 1 %; 10 % is an order of magnitude worse -- the
#: interface then no longer follows the numerical model closely enough for
#: the test to stand for the emulated structure (section 4.2 calls such a
#: run "highly inaccurate").
DEFAULT_CRIT_BOUND_PCT = 10.0

#: the definition of unstable written into every result
UNSTABLE = ("unstable = the run aborted (interlock or divergence detection; critical), or, for "
            "critical_error, aborted or its Eq. (5.10) rms_crit exceeded crit_bound_pct")



@dataclass(frozen=True)
class RunPoint:
    """The verdict of one run at one value of the key.

    Attributes
    ----------
    value : float
        The key's value (its own unit).
    stable : bool
        Not aborted (verdict 1 of the module docstring).
    within_bound : bool
        Stable and ``rms_crit <= crit_bound`` (verdict 2; a run without an
        rms criterion counts as within).
    reason : str or None
        The abort reason, or the bound exceeded.
    status : str
        ``completed`` / ``aborted``.
    t_abort_s : float or None
        Simulated time of the abort (s).
    rms_crit : float or None
        Largest Eq. (5.10) rms criterion over the interface actuators (%).
    folder : str
        The run folder.
    reused : bool
        The folder already held the run (resume).
    """

    value: float
    stable: bool
    within_bound: bool
    reason: str | None
    status: str
    t_abort_s: float | None
    rms_crit: float | None
    folder: str
    reused: bool = False

    def to_dict(self) -> dict:
        """JSON-ready dictionary."""
        return asdict(self)


def run_point(value: float, summary: dict, folder: str, crit_bound: float,
              reused: bool = False) -> RunPoint:
    """The verdicts of one run's ``summary.json`` (definition in the module docstring)."""
    aborted = summary.get("status") == "aborted" or summary.get("stable") is False
    crits = [a.get("rms_crit") for a in summary.get("actuators", {}).values()]
    crits = [float(c) for c in crits if c is not None and math.isfinite(c)]
    rms = max(crits) if crits else None
    reason = summary.get("abort_reason") or ("response diverged" if aborted else None)
    within = not aborted and (rms is None or rms <= crit_bound)
    if not aborted and not within:
        reason = f"rms_crit {rms:.3g} % > {crit_bound:g} %"
    t_abort = summary.get("abort_time_s") if aborted else None
    return RunPoint(float(value), not aborted, within, reason, str(summary.get("status")),
                    None if t_abort is None else float(t_abort), rms, str(folder), reused)


@dataclass
class MeasuredEdge:
    """The measured edge of one key (see the module docstring for the definitions)."""

    scenario: str
    param: str
    range: tuple[float, float]
    tol: float
    crit_bound_pct: float
    critical: float | None
    stable_side: str | None
    bracket: tuple[float, float] | None
    critical_error: float | None
    stable_side_error: str | None
    bracket_error: tuple[float, float] | None
    message: str | None
    non_monotone: bool
    rounds: int
    runs: list[RunPoint] = field(default_factory=list)
    definition: str = UNSTABLE
    late_abort: str | None = None

    def to_dict(self) -> dict:
        """JSON-ready dictionary (``runs`` sorted by value)."""
        d = asdict(self)
        d["runs"] = [r.to_dict() for r in sorted(self.runs, key=lambda r: r.value)]
        return d


# ----------------------------------------------------------------- input checks
def parse_range(text: str, name: str = "--range") -> tuple[float, float]:
    """``"LO:HI"`` -> ``(lo, hi)``, finite, ``lo < hi`` (else :class:`ScenarioError`)."""
    parts = str(text).split(":")
    try:
        lo, hi = (float(p) for p in parts) if len(parts) == 2 else (None, None)
    except ValueError:
        lo, hi = None, None
    if lo is None or not (math.isfinite(lo) and math.isfinite(hi)):
        raise ScenarioError(name, text, "expected LO:HI, two finite numbers")
    if not lo < hi:
        raise ScenarioError(name, text, "LO must be < HI")
    return lo, hi


def default_tol(lo: float, hi: float) -> float:
    """2 % of the range: about six bisection rounds (three k-section rounds on two workers)."""
    return 0.02 * (hi - lo)


def check_param(scenario: str, key: str, lo: float, hi: float,
                overrides: Sequence[str] = ()) -> MarginKey:
    """Refuse a key that cannot be swept (the rule of :mod:`vlab.margins.keys`).

    Returns the :class:`~vlab.margins.keys.MarginKey` that sets and rounds
    the key's values; raises ``ScenarioError`` naming the key or range.
    """
    return margin_key(scenario, key, lo, hi, overrides)


# -------------------------------------------------------------------- bisection
def _bracket(points: dict[float, RunPoint], attr: str):
    """``(stable_side, (stable value, unstable value) or None, non_monotone)``."""
    xs = sorted(points)
    ok = [getattr(points[x], attr) for x in xs]
    if ok[0] == ok[-1]:
        return None, None, False
    side = "below" if ok[0] else "above"
    order = range(len(xs)) if side == "below" else range(len(xs) - 1, -1, -1)
    order = list(order)
    first = next(i for i, j in enumerate(order) if not ok[j])
    a, b = xs[order[first - 1]], xs[order[first]]
    non_monotone = any(ok[j] for j in order[first:])
    return side, (a, b), non_monotone


def _points(br: tuple[float, float], k: int, mk: MarginKey) -> list[float]:
    a, b = sorted(br)
    return [mk.clean(v) for v in np.linspace(a, b, k + 2)[1:-1]]


def _evaluate(sweep: Sweep, scenario: str, key: str, values: list[float], mk: MarginKey,
              overrides: Sequence[str], runs_dir: Path, crit_bound: float) -> list[RunPoint]:
    jobs = [Job(scenario, (*overrides, mk.override(v)), str(runs_dir / folder_name(key, v)),
                report=False) for v in values]
    return [run_point(v, r.summary, r.job.folder, crit_bound, r.reused)
            for v, r in zip(values, sweep.run(jobs), strict=True)]


def measure_edge(scenario: str, key: str, lo: float, hi: float, *, sweep: Sweep,
                 runs_dir: str | Path, overrides: Sequence[str] = (), tol: float | None = None,
                 crit_bound: float = DEFAULT_CRIT_BOUND_PCT, k: int | None = None
                 ) -> MeasuredEdge:
    """Measure the edge of ``key`` in ``[lo, hi]`` by k-section on full runs.

    Parameters
    ----------
    scenario : str
        Scenario name or TOML path.
    key : str
        Numeric scenario key (:func:`check_param` states which are accepted).
    lo, hi : float
        The range, in the key's own unit.
    sweep : Sweep
        The open cluster the runs go to.
    runs_dir : path
        Parent of the run folders ``<key>=<value>`` (resumed when present).
    overrides : sequence of str
        ``KEY=VALUE`` overrides common to every run.
    tol : float, optional
        Bracket width at which to stop (key's unit; default :func:`default_tol`).
    crit_bound : float
        Bound on ``rms_crit`` (%) of the second verdict.
    k : int, optional
        Interior points per round (default: the cluster's workers; 1 is bisection).

    Returns
    -------
    MeasuredEdge
    """
    mk = check_param(scenario, key, lo, hi, overrides)
    tol = default_tol(lo, hi) if tol is None else float(tol)
    if not (math.isfinite(tol) and 0 < tol < hi - lo):
        raise ScenarioError("--tol", tol, f"must be > 0 and < the range width {hi - lo:g}")
    tol = max(tol, mk.quantum or 0.0)
    k = k or sweep.n_workers
    runs_dir = Path(runs_dir)
    points: dict[float, RunPoint] = {}
    todo, rounds = [mk.clean(lo), mk.clean(hi)], 0
    while todo:
        for p in _evaluate(sweep, scenario, key, todo, mk, overrides, runs_dir, crit_bound):
            points[p.value] = p
        rounds += 1
        todo = []
        open_ = {tuple(sorted(br)) for br in (_bracket(points, a)[1] for a in
                                              ("stable", "within_bound"))
                 if br is not None and abs(br[1] - br[0]) > tol}
        for br in sorted(open_):  # the workers shared between the two edges
            todo += [v for v in _points(br, max(1, k // len(open_)), mk)
                     if v not in points and v not in todo]
    edge = _edge(scenario, key, (lo, hi), tol, crit_bound, points, rounds)
    edge.late_abort = _late_abort(edge, points, scenario, overrides)
    return edge


#: an abort in the last tenth of the run, next to the edge, is flagged (:func:`_late_abort`)
LATE_FRACTION = 0.9


def _late_abort(edge: MeasuredEdge, points: dict[float, RunPoint], scenario: str,
                overrides: Sequence[str]) -> str | None:
    """A note when the aborted run next to the edge tripped near the end of the run.

    Near the edge the unstable mode grows slowly, so the verdict there depends
    on how long the test lasts: a longer run may move the edge.
    """
    from vlab.scenarios.loader import load_scenario

    if edge.bracket is None:
        return None
    bad = points[edge.bracket[1]]
    duration = float(load_scenario(scenario, list(overrides)).get("duration_s", 0.0) or 0.0)
    if bad.t_abort_s is None or not duration or bad.t_abort_s < LATE_FRACTION * duration:
        return None
    return (f"the aborted run next to the edge ({edge.param} = {bad.value:g}) tripped at "
            f"t = {bad.t_abort_s:.2f} s of {duration:g} s: the mode grows slowly near the edge "
            "and a longer run may move it")


def _edge(scenario, key, rng, tol, crit_bound, points, rounds) -> MeasuredEdge:
    side, br, nm1 = _bracket(points, "stable")
    side_e, br_e, nm2 = _bracket(points, "within_bound")
    message = None
    if br is None:
        verdict = "stable" if points[min(points)].stable else "aborted"
        message = f"no abort edge in [{rng[0]:g}, {rng[1]:g}]: both ends {verdict}"
    return MeasuredEdge(
        scenario, key, (float(rng[0]), float(rng[1])), float(tol), float(crit_bound),
        None if br is None else float(np.mean(br)), side, br,
        None if br_e is None else float(np.mean(br_e)), side_e, br_e, message,
        bool(nm1 or nm2), rounds, list(points.values()))


# -------------------------------------------------------------------- 2-D map
@dataclass
class StabilityMap:
    """A grid of verdicts over two keys.

    Attributes
    ----------
    keys : tuple of str
        ``(key1, key2)``: key1 along the columns, key2 along the rows.
    values1, values2 : list of float
        Grid values of each key.
    stable : list of list of bool
        ``stable[i][j]``: verdict 1 at ``(values1[j], values2[i])``.
    within_bound : list of list of bool
        Verdict 2 at the same points.
    row_edges : list of float or None
        Each row's abort edge along key1 (middle of the first change from
        the stable end), ``None`` when the row has none.
    runs : list of RunPoint
        Every run (``value`` is key1's; the folder names both).
    """

    scenario: str
    keys: tuple[str, str]
    values1: list[float]
    values2: list[float]
    stable: list[list[bool]]
    within_bound: list[list[bool]]
    row_edges: list[float | None]
    row_edges_error: list[float | None]
    crit_bound_pct: float
    runs: list[RunPoint] = field(default_factory=list)
    definition: str = UNSTABLE

    def to_dict(self) -> dict:
        """JSON-ready dictionary."""
        d = asdict(self)
        d["runs"] = [r.to_dict() for r in self.runs]
        return d


def stability_map(scenario: str, axis1: tuple[str, tuple[float, float], int],
                  axis2: tuple[str, tuple[float, float], int], *, sweep: Sweep,
                  runs_dir: str | Path, overrides: Sequence[str] = (),
                  crit_bound: float = DEFAULT_CRIT_BOUND_PCT) -> StabilityMap:
    """Run the ``n1 x n2`` grid of two keys (each axis ``(key, (lo, hi), n)``, n >= 2).

    Every grid point is one full run (folder ``<key2>=<v2>,<key1>=<v1>``
    under ``runs_dir``, resumed when present), all submitted at once.
    """
    axes = []
    for name, (key, (lo, hi), n) in (("--points", axis1), ("--points", axis2)):
        if isinstance(n, bool) or not isinstance(n, int) or n < 2:
            raise ScenarioError(name, n, f"grid of {key} needs a whole number >= 2 of points")
        mk = check_param(scenario, key, lo, hi, overrides)
        axes.append((key, [mk.clean(v) for v in np.linspace(lo, hi, n)], mk))
    (k1, v1, w1), (k2, v2, w2) = axes
    if k1 == k2:
        raise ScenarioError("--param", k2, "the two keys of a map must differ")
    runs_dir = Path(runs_dir)
    flat = [(a, b) for b in v2 for a in v1]  # row by row: key2 slowest
    jobs = [Job(scenario, (*overrides, w2.override(b), w1.override(a)),
                str(runs_dir / f"{folder_name(k2, b)},{folder_name(k1, a)}"), report=False)
            for a, b in flat]
    runs = [run_point(a, r.summary, r.job.folder, crit_bound, r.reused)
            for (a, _), r in zip(flat, sweep.run(jobs), strict=True)]
    n1 = len(v1)
    rows = [runs[i * n1:(i + 1) * n1] for i in range(len(v2))]
    stable = [[p.stable for p in row] for row in rows]
    within = [[p.within_bound for p in row] for row in rows]
    edges = [_row_edge(row, "stable") for row in rows]
    edges_e = [_row_edge(row, "within_bound") for row in rows]
    return StabilityMap(scenario, (k1, k2), v1, v2, stable, within, edges, edges_e,
                        float(crit_bound), runs)


def _row_edge(row: list[RunPoint], attr: str) -> float | None:
    _, br, _ = _bracket({p.value: p for p in row}, attr)
    return None if br is None else float(np.mean(br))
