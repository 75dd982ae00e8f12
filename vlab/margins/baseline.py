"""Stability margins kept as regression baselines (``tests/baselines/margins.json``).

A lab keeps the margins of its standard tests and checks that a change of
model, controller or code does not move them.  Each baseline entry names a
scenario, its overrides, what is measured and the value with a tolerance:

``kind = "spectral_radius"``
    the dominant mode of the linearised loop (:func:`vlab.margins.loop.linear_loop`);
``kind = "analytical"``
    the predicted edge of ``param`` in ``range`` (:func:`vlab.margins.analytical.analytical_edge`);
``kind = "measured"``
    the edge found by bisection on full runs (:mod:`vlab.margins.measured`; long).

:func:`check_entries` recomputes entries and returns the deviations beyond
tolerance; :func:`update_baseline` rewrites the file on purpose and returns
the diff (``vlab margins --update-baseline``).
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

__all__ = ["Deviation", "check_entries", "compute_entry", "load_baseline", "update_baseline"]

KINDS = ("spectral_radius", "analytical", "measured")


@dataclass(frozen=True)
class Deviation:
    """One baseline entry that moved beyond its tolerance."""

    name: str
    baseline: float | None
    now: float | None
    tol: float

    def __str__(self) -> str:
        return f"{self.name}: baseline {self.baseline!r}, now {self.now!r} (tolerance {self.tol:g})"


def load_baseline(path: str | Path) -> dict:
    """The baseline file as a dictionary (``{"entries": [...]}``)."""
    return json.loads(Path(path).read_text())


def compute_entry(entry: dict, measured: Callable[[dict], float | None] | None = None
                  ) -> float | None:
    """Recompute one entry's value (in its own unit).

    ``measured(entry)`` computes a ``"measured"`` entry (the measured-margin
    runner); without it such entries raise ``ValueError``.
    """
    kind = entry["kind"]
    overrides = list(entry.get("overrides", []))
    loop_kw = dict(entry.get("loop", {}))
    if kind == "spectral_radius":
        from vlab.margins.loop import linear_loop

        return float(linear_loop(entry["scenario"], overrides, **loop_kw).mode().rho)
    if kind == "analytical":
        from vlab.margins.analytical import analytical_edge

        lo, hi = entry["range"]
        edge = analytical_edge(entry["scenario"], entry["param"], lo, hi, overrides=overrides,
                               tol=entry.get("bisect_tol"), scan=entry.get("scan", 6),
                               **loop_kw)
        return edge.critical
    if kind == "measured":
        if measured is None:
            raise ValueError(f"{entry['name']}: a measured entry needs the run-based runner")
        return measured(entry)
    raise ValueError(f"{entry['name']}: unknown kind {kind!r}; choose from {KINDS}")


def _moved(base: float | None, now: float | None, tol: float) -> bool:
    if base is None or now is None:
        return (base is None) != (now is None)
    return not math.isclose(base, now, rel_tol=0.0, abs_tol=tol)


def check_entries(entries: Iterable[dict], measured=None) -> list[Deviation]:
    """Recompute ``entries``; the ones beyond their absolute tolerance ``tol``."""
    out = []
    for e in entries:
        now = compute_entry(e, measured)
        if _moved(e.get("value"), now, float(e["tol"])):
            out.append(Deviation(e["name"], e.get("value"), now, float(e["tol"])))
    return out


def update_baseline(path: str | Path, kinds: Iterable[str] = ("spectral_radius", "analytical"),
                    measured=None) -> str:
    """Recompute the entries of ``kinds`` and rewrite the file; the diff as text.

    Written to a temporary file and moved into place (never half-written).
    """
    path = Path(path)
    data = load_baseline(path)
    kinds = set(kinds)
    lines = []
    for e in data["entries"]:
        if e["kind"] not in kinds:
            continue
        now = compute_entry(e, measured)
        old = e.get("value")
        if old != now:
            lines.append(f"{e['name']}: {old!r} -> {now!r}")
        e["value"] = now
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(data, indent=2) + "\n")
    tmp.replace(path)
    return "\n".join(lines) if lines else "no change"
