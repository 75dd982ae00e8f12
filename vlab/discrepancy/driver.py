"""The discrepancy loop written once (docs/discrepancy.md, "One round").

Every twin (:class:`vlab.core.protocols.Twin`) runs the same greedy loop,
the way sections 3.2.5 and 5.3.3 of the reference found the bearing Coulomb
term and the gapped-spring dead zone, made systematic:

1. replay the record through the twin; stop with "no missing effect" when
   the gap (:func:`vlab.discrepancy.localise.gap`, 1 = sensor noise) is at
   most ``noise_gap``;
2. the twin's :class:`Strategy` localises the residual, screens its
   vocabulary and fits the best candidates (:meth:`Strategy.propose`);
3. select (:func:`select`): on the held-back segments the penalised
   criterion ``J = N_eff ln(gap_val^2) + p ln(N_eff)`` (``N_eff``: two
   independent residual samples per period of the 25 Hz analysis band,
   ``p`` parameters); the candidate with the largest fall of ``J`` from its
   baseline is taken when ``J`` falls and the held-back gap falls by at least
   ``min_improvement``;
4. polish (:meth:`Strategy.polish`) and keep the effect only if the
   full-record gap falls by ``min_improvement`` too; else stop.

:class:`Settings` are the scenario's ``discrepancy.*`` keys; :class:`Result`
(with one :class:`Round` of evidence per round) renders ``findings.json``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from vlab.core.errors import ScenarioError
from vlab.discrepancy import localise

__all__ = ["Accepted", "Proposal", "Result", "Round", "Settings", "Strategy", "Trial", "drive",
           "select", "settings_from_scenario"]

#: Analysis band of the criterion's effective sample count, Hz.
_BAND_HZ = 25.0


@dataclass
class Settings:
    """Workflow settings (scenario ``discrepancy.*`` keys).

    Attributes
    ----------
    max_effects : int
        Most effects added.
    noise_gap : float
        Gap at or below which the residual counts as noise.
    min_improvement : float
        Least relative reduction of the held-back gap for an effect to count.
    fit_window_s : float
        Length of the replay window of the output-error fits, s.
    fit_timestep_s, final_timestep_s : float
        MuJoCo step of the fits and of the full-record replays, s.
    n_fit : int
        Candidates fitted per round (best screened physical ones).
    max_evaluations : int
        Replay budget of one candidate fit (least squares, finite-difference
        Jacobian replays included; doubled for a two-effect candidate).
    polish_evaluations : int
        Replays (at ``final_timestep_s``) of the joint polish of every physical
        effect of the twin.
    min_screen : float
        Least fraction of the remaining missing-force energy a physical
        candidate must explain to be fitted (significance of the screening).
    """

    max_effects: int = 3
    noise_gap: float = 1.3
    min_improvement: float = 0.1
    fit_window_s: float = 6.0
    fit_timestep_s: float = 5e-4
    final_timestep_s: float = 1e-4
    n_fit: int = 3
    max_evaluations: int = 18
    polish_evaluations: int = 12
    min_screen: float = 0.05


@dataclass
class Round:
    """Evidence of one round: what was screened and tried, what was chosen.

    ``indistinguishable_from`` names entries that fit as well as the chosen
    one (``"effect at where"``; the column twin's EI change and connection
    flexibility in the linear range).
    """

    gap_before: float
    window_s: tuple
    screened: list
    tried: list
    chosen: Any = None
    gap_after: float | None = None
    sim_after: dict | None = None
    indistinguishable_from: list = field(default_factory=list)


@dataclass
class Result:
    """Outcome of the discrepancy loop (:func:`drive`).

    ``label`` is written as ``"twin"`` into the findings when set (the column
    twin); ``maps`` holds the residual maps of the report; ``n_replays``
    counts the replays where a strategy counts them.
    """

    twin: Any
    noise: dict
    gap_before: float
    gap_after: float
    sim_before: dict
    sim_after: dict
    rounds: list = field(default_factory=list)
    effects: list = field(default_factory=list)
    maps: dict = field(default_factory=dict)
    label: str | None = None
    n_replays: int | None = None

    def findings(self) -> dict:
        """The ``findings.json`` content (docs/discrepancy.md)."""
        effects = []
        for r in self.rounds:
            if r.chosen is None:
                continue
            e = {**r.chosen.as_dict(), "gap_before": r.gap_before, "gap_after": r.gap_after}
            if r.indistinguishable_from:
                e["indistinguishable_from"] = r.indistinguishable_from
            effects.append(e)
        out = {"gap_before": self.gap_before, "gap_after": self.gap_after, "effects": effects,
               "noise": self.noise}
        if self.label is not None:
            out["twin"] = self.label
        out["conclusion"] = ("no missing effect" if not self.effects else
                             f"{len(self.effects)} effect(s) added")
        return out


@dataclass
class Trial:
    """One fitted candidate of a round.

    Attributes
    ----------
    effects : list of Effect
        What the candidate adds (two for a pair).
    sim : dict
        Its replay on the selection samples.
    n_parameters : int
        ``p`` of the criterion.
    reduction : float or None
        Fraction of the residual its screening explained (None: sensor entry).
    crit0, gap0 : float
        Baseline criterion and held-back gap it is compared with.
    extra : object
        Strategy data carried to :meth:`Strategy.polish` (a replay, a twin).
    """

    effects: list
    sim: dict
    n_parameters: int
    reduction: float | None
    crit0: float
    gap0: float
    extra: Any = None
    gap_val: float = float("nan")
    dj: float = float("nan")


@dataclass
class Proposal:
    """A round's evidence, its fitted candidates and the selection samples.

    ``seg`` holds the measured channels on the samples of the trials' ``sim``;
    ``val`` is the held-back mask on them; ``gap_val0`` the twin's held-back gap.
    """

    round: Round
    trials: list
    seg: dict
    val: np.ndarray
    gap_val0: float


@dataclass
class Accepted:
    """The twin after the chosen candidate, polished, and its full-record replay and gap."""

    twin: Any
    sim: dict
    gap: float
    chosen: list
    extra: Any = None

    @property
    def names(self) -> str:
        return " + ".join(f"{e.effect} at {e.where}" for e in self.chosen)


class Strategy(Protocol):
    """What differs between twins: screening, fitting, polishing, bookkeeping."""

    #: the nominal-replay message's subject, the stop message's noun, the rejected gap's name
    nominal: str
    noun: str
    full_gap: str
    #: ``"twin"`` of the findings (None: not written)
    label: str | None

    def start(self, twin) -> tuple[dict, dict]:
        """``(noise RMS per compared channel, full-record replay of the nominal twin)``."""

    def n_added(self, twin, result: Result) -> int:
        """Effects counted against ``max_effects``."""

    def propose(self, twin, sim: dict, gap: float) -> Proposal:
        """Localise, screen, fit: the round's candidates."""

    def polish(self, twin, best: Trial) -> Accepted:
        """The twin with ``best`` added (and refined), replayed on the whole record."""

    def rejected(self, rnd: Round, acc: Accepted) -> None:
        """Record that ``acc`` did not shrink the full-record gap."""

    def record(self, result: Result, rnd: Round, acc: Accepted, say) -> None:
        """Book the accepted effect into the rounds (and log it)."""

    def finish(self, result: Result, say) -> None:
        """Final bookkeeping (``result.twin``, ``sim_after``, ``gap_after`` are set)."""


def segments(n: int, dt_s: float, burn_s: float = 0.5, seg_s: float = 0.5):
    """Training (even) and held-back (odd) segment masks after a burn-in."""
    idx = np.arange(n)
    burn = int(round(burn_s / dt_s))
    seg = ((idx - burn) // max(1, int(round(seg_s / dt_s)))) % 2
    return (idx >= burn) & (seg == 0), (idx >= burn) & (seg == 1)


def criterion(g_val: float, n_val: int, dt_s: float, p: int) -> float:
    """``J = N_eff ln(gap_val^2) + p ln(N_eff)``, ``N_eff = 2 * 25 Hz * n_val * dt_s``."""
    n_eff = max(2.0, n_val * 2 * _BAND_HZ * dt_s)
    return float(n_eff * np.log(g_val ** 2) + p * np.log(n_eff))


def seg_gap(meas_seg: dict, sim: dict, noise: dict, mask: np.ndarray) -> float:
    """The gap on the samples ``mask``."""
    return float(np.sqrt(np.mean([np.mean((meas_seg[c][mask] - sim[c][mask]) ** 2) / noise[c] ** 2
                                  for c in sim])))


def residual_vector(seg: dict, sim: dict, noise: dict, mask: np.ndarray) -> np.ndarray:
    """Noise-normalised residuals of every channel on ``mask``, stacked (the gap's terms)."""
    return np.concatenate([(seg[c][mask] - sim[c][mask]) / noise[c] for c in sim]) / np.sqrt(
        len(sim) * max(1, int(mask.sum())))


def select(prop: Proposal, noise: dict, dt_s: float, settings: Settings) -> Trial | None:
    """Score every trial on the held-back samples; the best one that passes, or None.

    Fills each trial's ``gap_val`` and ``dj`` (criterion change from its baseline)
    and the round's ``tried`` evidence (sorted by ``dj``).
    """
    n_val = int(prop.val.sum())
    best = None
    for tr in prop.trials:
        tr.gap_val = seg_gap(prop.seg, tr.sim, noise, prop.val)
        crit = criterion(tr.gap_val, n_val, dt_s, tr.n_parameters)
        tr.dj = crit - tr.crit0
        prop.round.tried.append({"effects": [e.as_dict() for e in tr.effects],
                                 "gap_val": tr.gap_val, "criterion_change": tr.dj,
                                 "screening_reduction": tr.reduction,
                                 "n_parameters": tr.n_parameters})
        ok = crit < tr.crit0 and tr.gap_val <= (1 - settings.min_improvement) * tr.gap0
        if ok and (best is None or tr.dj < best.dj):
            best = tr
    prop.round.tried.sort(key=lambda d: d["criterion_change"])
    return best


def drive(strategy: Strategy, meas, twin, settings: Settings,
          log: Callable[[str], None] | None = None) -> Result:
    """The greedy loop (module docstring) of ``strategy`` from the nominal ``twin``."""
    say = log or (lambda _m: None)
    noise, sim = strategy.start(twin)
    gap0 = localise.gap(meas, sim, noise)
    result = Result(twin, noise, gap0, gap0, sim, sim, label=strategy.label)
    current = gap0
    say(f"{strategy.nominal}: gap {gap0:.3f}")
    while strategy.n_added(twin, result) < settings.max_effects and current > settings.noise_gap:
        prop = strategy.propose(twin, sim, current)
        best = select(prop, noise, meas.dt_s, settings)
        result.rounds.append(prop.round)
        if best is None:
            say(f"no {strategy.noun} improves the held-back gap {prop.gap_val0:.3f} enough: stop")
            break
        acc = strategy.polish(twin, best)
        if acc.gap > (1 - settings.min_improvement) * current:
            strategy.rejected(prop.round, acc)
            say(f"{acc.names} does not shrink the {strategy.full_gap} "
                f"({current:.3f} -> {acc.gap:.3f}): stop")
            break
        strategy.record(result, prop.round, acc, say)
        twin, sim, current = acc.twin, acc.sim, acc.gap
    result.twin, result.gap_after, result.sim_after = twin, current, sim
    strategy.finish(result, say)
    return result


def settings_from_scenario(sc, max_effects: int | None = None) -> Settings:
    """:class:`Settings` from a scenario's ``discrepancy.*`` keys (and ``--max-effects``).

    Raises
    ------
    ScenarioError
        Naming the key and value that is out of range.
    """
    s = Settings()
    pos = {"max_effects": int, "noise_gap": float, "min_improvement": float,
           "fit_window_s": float, "n_fit": int, "max_evaluations": int}
    for key, typ in pos.items():
        val = sc.get(f"discrepancy.{key}")
        if val is not None:
            if not val > 0 or (key == "min_improvement" and not val < 1):
                raise ScenarioError(f"discrepancy.{key}", val, "must be > 0"
                                    + (" and < 1" if key == "min_improvement" else ""))
            setattr(s, key, typ(val))
    for key, attr in (("fit_timestep_ms", "fit_timestep_s"),
                      ("final_timestep_ms", "final_timestep_s")):
        val = sc.get(f"discrepancy.{key}")
        if val is not None:
            if not 0 < val <= 1.0:
                raise ScenarioError(f"discrepancy.{key}", val, "must be in (0, 1] ms")
            setattr(s, attr, float(val) * 1e-3)
    if max_effects is not None:
        if max_effects < 0:
            raise ScenarioError("--max-effects", max_effects, "must be >= 0")
        s.max_effects = max_effects
    return s
