"""The output folder of ``vlab margins``: ``margins.json``, tables, figure, report.

``DIR/margins.json``
    ``scenario``, ``param``, ``range``, ``critical`` (measured abort edge,
    the key's unit), ``stable_side``, ``critical_error`` (edge of the
    rms_crit bound), ``bracket``/``bracket_error``, ``tol``,
    ``crit_bound_pct``, ``definition``, ``message``, ``analytical``
    (:meth:`vlab.margins.analytical.AnalyticalEdge.to_dict` or ``null`` with
    ``analytical_reason``), ``runs`` (``value``, ``stable``, ``within_bound``,
    ``reason``, ``status``, ``t_abort_s``, ``rms_crit``, ``folder`` relative
    to DIR) and, with ``--sensitivity``, ``sensitivity``.  A 2-D map has
    ``param`` and ``range`` as pairs, ``critical`` as the per-row edges and
    ``map`` (:class:`vlab.margins.measured.StabilityMap` without its runs).
``DIR/map.csv``, ``DIR/map.md``, ``DIR/map.png``
    The 2-D map as tables (one row per value of the second key, ``ok`` /
    ``crit`` / ``abort`` per value of the first) and as a figure.
``DIR/report.html``
    :func:`vlab.viz.margins_report.write_margins_report`.
``DIR/runs/<key>=<value>/``
    Every run's own folder (``vlab report`` reads them).
"""

from __future__ import annotations

import csv
import json
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from vlab.core.errors import ModelError, ScenarioError
from vlab.runs.folder import staged_folder
from vlab.runs.run import default_folder

__all__ = ["analytical_for", "fidelity_warning", "prepare_out", "staged",
           "write_outputs"]


def prepare_out(out: str | Path | None, scenario: str, *, force: bool = False) -> Path:
    """The output folder (default ``runs/margins-<scenario>-<UTC>``), refused if unusable."""
    path = Path(out) if out else default_folder(Path(scenario).stem, "margins-")
    if path.exists() and not path.is_dir():
        raise ScenarioError("--out", str(path), "is a file, not a folder")
    if path.is_dir() and any(path.iterdir()) and not force:
        raise ScenarioError("--out", str(path), "not empty (use --force to replace it)")
    return path


@contextmanager
def staged(out: Path, *, force: bool = False) -> Iterator[Path]:
    """:func:`vlab.runs.staged_folder` keeping the old folder's ``runs/`` (resume)."""
    with staged_folder(out, force=force, keep=("runs", "sensitivity")) as tmp:
        yield tmp


def analytical_for(scenario: str, key: str, lo: float, hi: float,
                   overrides: Sequence[str] = ()) -> dict:
    """``{"analytical": dict or None, "analytical_reason": str or None}`` of the predicted edge."""
    try:
        from vlab.margins.analytical import analytical_edge

        edge = analytical_edge(scenario, key, lo, hi, overrides=tuple(overrides))
    except NotImplementedError as exc:
        return {"analytical": None, "analytical_reason": f"not available: {exc}"}
    except (ScenarioError, ModelError) as exc:
        return {"analytical": None, "analytical_reason": str(exc)}
    d = edge.to_dict()
    out = {"analytical": d, "analytical_reason": d.get("reason")}
    from vlab.margins.analytical import yielded_overrides

    yielded = yielded_overrides(scenario, overrides)
    if yielded is not None and d.get("critical") is not None:
        y = analytical_edge(scenario, key, lo, hi, overrides=tuple(yielded))
        out["analytical_yielded"] = {**y.to_dict(), "overrides": yielded[len(overrides):]}
    return out


def _relative(res: dict, base: Path) -> None:
    for r in res.get("runs", []):
        try:
            r["folder"] = str(Path(r["folder"]).relative_to(base))
        except ValueError:
            pass


def _map_tables(base: Path, m: dict) -> None:
    k1, k2 = m["keys"]
    cells = [["abort" if not s else ("ok" if w else "crit")
              for s, w in zip(srow, wrow, strict=True)]
             for srow, wrow in zip(m["stable"], m["within_bound"], strict=True)]
    head = [f"{k2} \\ {k1}", *[f"{v:g}" for v in m["values1"]], "edge"]
    rows = [[f"{v2:g}", *row, "-" if e is None else f"{e:.6g}"]
            for v2, row, e in zip(m["values2"], cells, m["row_edges"], strict=True)]
    with (base / "map.csv").open("w", newline="") as fh:
        csv.writer(fh).writerows([head, *rows])
    md = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    md += ["| " + " | ".join(r) + " |" for r in rows]
    (base / "map.md").write_text("\n".join(md) + "\n")


def fidelity_warning(scenario: str) -> str | None:
    """What is known about this scenario's margin against the reference (or ``None``)."""
    from vlab.margins import sensitivity
    from vlab.scenarios.loader import load_scenario

    try:
        name = load_scenario(scenario, []).get("name")
    except ScenarioError:
        return None
    return sensitivity.FIDELITY_WARNINGS.get(name)


def write_outputs(base: Path, res: dict) -> None:
    """``margins.json``, the 2-D tables and figure, and ``report.html`` into ``base``."""
    from vlab.viz.margins_report import map_figure, write_margins_report
    from vlab.viz.report import plt

    _relative(res, base)
    res.setdefault("fidelity_warning", fidelity_warning(res["scenario"]))
    if res.get("map") is not None:
        _map_tables(base, res["map"])
        fig = map_figure(res["map"], res.get("analytical_rows"))
        fig.tight_layout()
        fig.savefig(base / "map.png", dpi=100)
        plt.close(fig)
    (base / "margins.json").write_text(json.dumps(res, indent=2, default=_json) + "\n")
    write_margins_report(base / "report.html", res)


def _json(v: Any) -> Any:
    if isinstance(v, tuple):
        return list(v)
    if hasattr(v, "item"):
        return v.item()
    raise TypeError(f"not JSON-serialisable: {type(v).__name__}")
