"""Pre-recorded delay/amplitude histories by iteration with increasing amplitude (section 5.2.3.4).

Section 5.2.3.4 of the reference: "Since the test first needs to be
successfully run, for example with constant delay and amplitude factor
inputs, the excitation amplitude may need scaling down.  From the results
of this initial test, the delay and amplitude factor records are worked out
by comparison of the actuator command with the actual output.  The records
are then used in a new test, in place of the constant inputs.  If the test
amplitude had to be decreased to conduct the initial run, it can be
increased, either to its nominal value or to another intermediate value.
Once the nominal amplitude value has been reached, a final iteration is
carried out to ensure valid records are used in subsequent tests."

:func:`iterate_prerecorded` carries this out with vlab's own pieces, by API:

1. stage 0 runs the scenario (:func:`vlab.runs.run_scenario`) at the
   first amplitude fraction with its constant ``compensation.delay_ms`` /
   ``amplitude_factor``;
2. every completed stage is turned into a record by
   :func:`vlab.studies.compare.prerecord_from_run` (command against actual
   output, section 4.3); the ``pre-recorded`` estimator filters it with the
   zero-phase four-pole 5 Hz Butterworth
   (:func:`vlab.compensation.estimators.zero_phase_filter`);
3. each further amplitude fraction is run with ``estimator = "pre-recorded"``
   and the previous stage's record;
4. with ``final_check`` one more run at the last (nominal) fraction uses the
   record made at that amplitude.

The one-pass procedure of :func:`vlab.studies.compare.prerecord_from_run`
(constant run at full amplitude, then a pre-recorded run) is
``iterate_prerecorded(..., scales=(1.0,))``.  The amplitude is scaled through
``excitation.amplitude_mm`` (sine sweeps) or ``excitation.scale`` (ground
motions); the time axis of the record is the same at every amplitude, so a
record from a lower amplitude plays back at the same sweep frequencies.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from vlab.core.errors import ScenarioError
from vlab.runs import read_run, run_scenario

__all__ = ["Stage", "amplitude_overrides", "iterate_prerecorded", "stage_table"]


@dataclass(frozen=True)
class Stage:
    """One run of the iteration and the record made from it.

    Attributes
    ----------
    index : int
        0 for the constant-input run.
    scale : float
        Fraction of the nominal excitation amplitude.
    estimator : str
        ``constant`` or ``pre-recorded``.
    run_dir : Path
        The run folder (``summary.json``, ``timeseries.npz``).
    record_in : Path or None
        Record played back (None for the constant run).
    record_out : Path or None
        Record made from this run (None if it aborted).
    status : str
        ``completed`` or ``aborted``.
    abort_reason : str or None
        Why it aborted.
    mean_crit, rms_crit : dict
        Eq. (5.10) criteria per actuator, percent (``None`` if aborted early).
    delay_ms : dict
        Per actuator, (min, max) of the delay the estimator used (ms).
    """

    index: int
    scale: float
    estimator: str
    run_dir: Path
    record_in: Path | None
    record_out: Path | None
    status: str
    abort_reason: str | None
    mean_crit: dict = field(default_factory=dict)
    rms_crit: dict = field(default_factory=dict)
    delay_ms: dict = field(default_factory=dict)


def amplitude_overrides(scenario: str, scale: float, overrides: Sequence[str] = ()) -> list[str]:
    """``--set`` strings that scale the scenario's excitation amplitude by ``scale``.

    Raises
    ------
    ScenarioError
        For a scale outside (0, 10] or a scenario without excitation.
    """
    from vlab.scenarios.loader import load_scenario

    if not 0.0 < scale <= 10.0:
        raise ScenarioError("scales", scale, "amplitude fractions must be in (0, 10]")
    sc = load_scenario(scenario, list(overrides))
    kind = sc.values.get("excitation.kind", "none")
    if kind == "sine-sweep":
        key, nominal = "excitation.amplitude_mm", sc.values.get("excitation.amplitude_mm")
    elif kind == "ground-motion":
        key, nominal = "excitation.scale", sc.values.get("excitation.scale", 1.0)
    else:
        raise ScenarioError("excitation.kind", kind,
                            "the pre-recorded iteration needs a sine sweep or a ground motion")
    if not isinstance(nominal, (int, float)) or isinstance(nominal, bool):
        raise ScenarioError(key, nominal, "must be a number to be scaled")
    return [f"{key}={float(nominal) * float(scale)!r}"]


def _stage(index, scale, estimator, run_dir, record_in, record_out) -> Stage:
    rec = read_run(run_dir)
    summary = rec.summary
    acts = summary.get("actuators", {})
    delay_ms = {}
    if "delay_estimate_s" in rec.data:
        d = rec.data["delay_estimate_s"] * 1e3
        for j, name in enumerate(acts):
            delay_ms[name] = (float(d[:, j].min()), float(d[:, j].max()))
    return Stage(
        index=index, scale=float(scale), estimator=estimator, run_dir=Path(run_dir),
        record_in=record_in, record_out=record_out, status=summary["status"],
        abort_reason=summary.get("abort_reason"),
        mean_crit={k: v.get("mean_crit") for k, v in acts.items()},
        rms_crit={k: v.get("rms_crit") for k, v in acts.items()},
        delay_ms=delay_ms,
    )


def iterate_prerecorded(
    scenario: str,
    out_dir: str | Path,
    scales: Iterable[float] = (0.25, 0.5, 1.0),
    overrides: Sequence[str] = (),
    *,
    final_check: bool = True,
    record_kw: dict | None = None,
) -> list[Stage]:
    """The iterative pre-recorded procedure of section 5.2.3.4.

    Parameters
    ----------
    scenario : str
        Scenario name or TOML path (its ``[compensation]`` constant inputs
        are those of the first run).
    out_dir : str or Path
        Folder for the stage runs (``stage<k>-<scale>``) and records
        (``record<k>.npz``).
    scales : iterable of float
        Increasing fractions of the nominal excitation amplitude, the last
        normally 1.0.  ``(1.0,)`` is the one-pass procedure.
    overrides : sequence of str
        ``--set`` strings applied to every stage (e.g. a shorter
        ``duration_s``).
    final_check : bool
        Run once more at the last fraction with the record made at that
        amplitude (the reference's "final iteration").
    record_kw : dict, optional
        Keyword arguments of :func:`~vlab.studies.compare.prerecord_from_run`.

    Returns
    -------
    list of Stage
        In order; the iteration stops at the first aborted stage (no record
        can be made from it), which is the last element.

    Raises
    ------
    ScenarioError
        For bad input (before anything runs) or a run that cannot be
        characterised into a record.
    """
    from vlab.studies.compare import prerecord_from_run

    scales = [float(s) for s in scales]
    if not scales:
        raise ScenarioError("scales", scales, "give at least one amplitude fraction")
    if any(b < a for a, b in zip(scales, scales[1:], strict=False)):
        raise ScenarioError("scales", scales, "amplitude fractions must not decrease")
    plan = [(scales[0], "constant")] + [(s, "pre-recorded") for s in scales[1:]]
    if final_check or len(scales) == 1:
        plan.append((scales[-1], "pre-recorded"))
    base = [*overrides, 'compensation.estimator="constant"']
    for s, _ in plan:  # validate every stage's amplitude before running
        amplitude_overrides(scenario, s, base)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    stages: list[Stage] = []
    record: Path | None = None
    for k, (s, est) in enumerate(plan):
        sets = [*overrides, f'compensation.estimator="{est}"',
                *amplitude_overrides(scenario, s, overrides)]
        if est == "pre-recorded":
            sets.append(f'compensation.record="{record}"')
        run_dir, summary = run_scenario(scenario, sets, out_dir / f"stage{k}-{s:g}",
                                        record=False, quiet=True, force=True)
        rec_out = None
        if summary["status"] == "completed":
            rec_out = prerecord_from_run(run_dir, out_dir / f"record{k}.npz", **(record_kw or {}))
        stages.append(_stage(k, s, est, run_dir, record if est == "pre-recorded" else None,
                             rec_out))
        if rec_out is None:
            break
        record = rec_out
    return stages


def stage_table(stages: Iterable[Stage]) -> str:
    """Markdown table of the stages: amplitude, estimator, criteria per actuator."""
    lines = ["| stage | amplitude | estimator | status | mean_crit % | rms_crit % "
             "| delay used ms |", "|---|---|---|---|---|---|---|"]
    for st in stages:
        def fmt(d):
            return ", ".join("–" if v is None else f"{v:.2f}" for v in d.values())
        delay = ", ".join(f"{a:.1f}–{b:.1f}" for a, b in st.delay_ms.values())
        status = st.status if st.abort_reason is None else f"{st.status} ({st.abort_reason})"
        lines.append(f"| {st.index} | {st.scale:g} | {st.estimator} | {status} "
                     f"| {fmt(st.mean_crit)} | {fmt(st.rms_crit)} | {delay} |")
    return "\n".join(lines)
