"""Run the Chapter 7 column study (sections 7.4-7.5) and print its tables.

    python benchmarks/chapter7.py [--duration S] [--cases KEY,KEY] [--json OUT] [--pickle OUT]
                                  [--figures DIR]
    python benchmarks/chapter7.py --load results.pkl [--figures DIR]

Eleven 40 s runs of ``column-elcentro`` on a Dask process pool (about 4-8
minutes on 2 cores).  The numbers feed ``docs/validation-column.md``;
``--figures DIR`` also writes ``DIR/figure-7-8-storey-loops.png`` (the
storey force-displacement loops at 40 % and 60 %, Figure 7.8 of the
reference; needs the cases ``40-10-poly3`` and ``60-10-poly3``).
"""

from __future__ import annotations

import argparse
import json
import math
import pickle
import time
from pathlib import Path

import numpy as np

from vlab.studies.chapter7 import CASES, STUDY, linear_reference, newmark_limit_s, run_study


def _f(v, fmt=".1f") -> str:
    return "–" if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, fmt)


def _pair(p, fmt=".1f") -> str:
    return " / ".join(_f(v, fmt) for v in p) if p else "–"


def print_tables(res: dict) -> None:
    """Markdown tables of the study results (``{key: ColumnResult}``)."""
    print(f"Newmark explicit critical step (linear emulated building): "
          f"{1e3 * newmark_limit_s():.1f} ms\n")
    print("## Runs: status and response")
    print("| case | status | floor 1 / 2 / 11 / 20 peak mm | TMD peak mm "
          "| cycles (half-cycles) > 100 mm |")
    print("|---|---|---|---|---|")
    for r in res.values():
        st = r.status if r.status == "completed" else f"{r.status} at {r.abort_time_s:.2f} s"
        pk = r.peak_mm
        floors = " / ".join(_f(pk.get(f"floor{i}")) for i in (1, 2, 11, 20)) if pk else "–"
        print(f"| {r.label} | {st} | {floors} | {_f(pk.get('tmd'))} "
              f"| {r.cycles_above_100mm} ({r.halfcycles_above_100mm}) |")
    print("\n## Linear analysis of the emulated building (no hybrid loop, lsim)")
    print("| record scale | TMD | floor 1 / 2 / 11 / 20 peak mm | TMD peak mm "
          "| cycles (half-cycles) > 100 mm |")
    print("|---|---|---|---|---|")
    for scale, tmd in ((0.4, False), (0.6, False), (0.6, True)):
        lin = linear_reference(scale, tmd)
        pk = lin["peak_mm"]
        floors = " / ".join(_f(pk[f"floor{i}"]) for i in (1, 2, 11, 20))
        print(f"| {100 * scale:.0f} % | {'yes' if tmd else 'no'} | {floors} "
              f"| {_f(pk.get('tmd'))} | {lin['cycles_above_100mm']} "
              f"({lin['halfcycles_above_100mm']}) |")
    print("\n## Actuators: forces, synchronisation, command oscillation")
    print("| case | peak rig force act1 / act2 kN | rms_crit act1 / act2 % "
          "| rms error act1 / act2 mm | final delay act1 / act2 ms "
          "| oscillation index act1 / act2 % |")
    print("|---|---|---|---|---|---|")
    for r in res.values():
        print(f"| {r.label} | {_pair(r.peak_force_kN, '.2f')} | {_pair(r.rms_crit_pct, '.2f')} "
              f"| {_pair(r.rms_error_mm, '.3f')} | {_pair(r.delay_final_ms)} "
              f"| {_pair(r.oscillation_pct, '.2f')} |")
    print("\n## Storey loops (Figure 7.8)")
    print("| case | peak shear st.1 / st.2 kN | stiffness st.1 / st.2 N/mm (R^2) "
          "| largest loop st.1 / st.2 J | zeta_eq st.1 / st.2 % | total loop energy J "
          "| plastic rotation st.1 / st.2 mrad | first yield s "
          "| secant at peak st.1 / st.2 N/mm | shear at zero drift st.1 / st.2 kN |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in res.values():
        if r.status != "completed":
            continue
        r2 = " / ".join(f"{v:.4f}" for v in r.stiffness_r2)
        zeta = _pair(tuple(100 * z for z in r.zeta_eq_max), ".2f")
        print(f"| {r.label} | {_pair(r.peak_shear_kN, '.2f')} "
              f"| {_pair(r.stiffness_N_mm)} ({r2}) | {_pair(r.loop_energy_max_J, '.2f')} "
              f"| {zeta} | {_pair(r.loop_energy_total_J, '.1f')} "
              f"| {_pair(r.plastic_rotation_mrad, '.2f')} | {_pair(r.first_yield_s, '.2f')} "
              f"| {_pair(r.secant_at_peak_N_mm, '.0f')} "
              f"| {_pair(r.shear_at_zero_drift_kN, '.2f')} |")


#: the two runs of Figure 7.8 (10 ms, poly3, as in the reference's 40 % / 60 % tests)
FIGURE_CASES = ("40-10-poly3", "60-10-poly3")


def plot_storey_loops(res: dict, path: str | Path) -> Path | None:
    """Figure 7.8: storey shear against drift, both storeys, 40 % and 60 % of El Centro.

    One panel per storey (``storey_loops``: ``V1 = F1 + F2`` against ``x1``,
    ``V2 = F2`` against ``x2 - x1``), the two record scales overlaid, each
    labelled with its linear-part stiffness, secant stiffness at the peak
    drift and largest-loop energy; the reference's 702 / 693 N/mm as a
    dashed line.  Returns the PNG path, or ``None`` when a case is missing.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    runs = [res.get(k) for k in FIGURE_CASES]
    if any(r is None or r.status != "completed" or "drift_m" not in r.arrays for r in runs):
        print(f"figure 7.8 skipped: needs completed {', '.join(FIGURE_CASES)}")
        return None
    fig, axes = plt.subplots(1, 2, figsize=(9.0, 4.0), constrained_layout=True)
    k_ref = (702.0, 693.0)
    for j, ax in enumerate(axes):
        x_max = 0.0
        for r, colour, scale in zip(runs[::-1], ("tab:red", "tab:blue"), ("60 %", "40 %"),
                                    strict=True):  # 40 % drawn over 60 %
            x = 1e3 * r.arrays["drift_m"][:, j]
            v = 1e-3 * r.arrays["shear_N"][:, j]
            x_max = max(x_max, float(np.max(np.abs(x))))
            ax.plot(x, v, color=colour, lw=0.6 if scale == "60 %" else 0.9, alpha=0.85,
                    label=(f"{scale}: k {r.stiffness_N_mm[j]:.0f}, secant "
                           f"{r.secant_at_peak_N_mm[j]:.0f} N/mm, loop "
                           f"{r.loop_energy_max_J[j]:.1f} J"))
        xs = np.array([-x_max, x_max])
        ax.plot(xs, 1e-3 * k_ref[j] * xs, "k--", lw=0.8, label=f"reference {k_ref[j]:.0f} N/mm")
        ax.set_xlabel("storey drift " + ("x1" if j == 0 else "x2 - x1") + " (mm)")
        ax.set_ylabel(f"storey {j + 1} shear (kN)")
        ax.set_title(f"storey {j + 1}")
        ax.grid(True, lw=0.3)
        ax.legend(fontsize=7, loc="upper left")
    fig.suptitle("Figure 7.8 (vlab): column storey force-displacement, El Centro 40 % / 60 %, "
                 "Chang 10 ms", fontsize=9)
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=100)
    plt.close(fig)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=None, help="shorter runs (s)")
    ap.add_argument("--cases", default=",".join(STUDY), help=f"from {','.join(CASES)}")
    ap.add_argument("--json", default=None)
    ap.add_argument("--pickle", default=None, help="save the results")
    ap.add_argument("--load", default=None, help="print the tables of saved results")
    ap.add_argument("--figures", default=None, help="write the PNG figures into this folder")
    args = ap.parse_args()
    if args.load:
        with open(args.load, "rb") as fh:
            res = pickle.load(fh)
    else:
        t0 = time.perf_counter()
        res = run_study([k.strip() for k in args.cases.split(",") if k.strip()],
                        duration_s=args.duration)
        print(f"study: {time.perf_counter() - t0:.0f} s wall clock\n")
    print_tables(res)
    if args.figures:
        png = plot_storey_loops(res, Path(args.figures) / "figure-7-8-storey-loops.png")
        if png is not None:
            print(f"\nwrote {png}")
    if args.pickle:
        with open(args.pickle, "wb") as fh:
            pickle.dump(res, fh)
    if args.json:
        rows = {k: {a: b for a, b in vars(r).items() if a != "arrays"} for k, r in res.items()}
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=1, default=float)


if __name__ == "__main__":
    main()
