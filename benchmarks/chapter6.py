"""Chapter 6 studies as markdown tables: mdof10 (Table 6.3 layout), mdof50, DOF scaling (Table 6.4).

Usage::

    python benchmarks/chapter6.py                 # all three studies, full length
    python benchmarks/chapter6.py --study mdof10  # one study
    python benchmarks/chapter6.py --quick         # the test suite's short runs
    python benchmarks/chapter6.py --cache DIR     # reuse / store results as DIR/<study>.pkl
    python benchmarks/chapter6.py --study mdof50-loop  # spectral radius of the
                                                       # linear hybrid loop (no runs, ~1 min)

The cases run on Dask (processes, one per core): see
:mod:`vlab.studies.chapter6`.  The full studies take about 20 minutes on
two cores.
"""

from __future__ import annotations

import argparse
import math
import pickle
from pathlib import Path

from vlab.hybrid.taskcost import TABLE_6_3, TABLE_6_4, TABLE_6_4_NDOF
from vlab.studies import chapter6 as c6

STUDY_NAMES = ("mdof10", "mdof50", "dof-scaling")
#: main steps (ms) and scheme parameters of the loop analysis (section 6.8.2)
LOOP_STEPS_MS = (10.0, 15.0, 20.0, 22.5, 25.0, 30.0)
LOOP_SCHEMES = (("newmark-explicit", {}), ("chang", {}), ("osm", {}),
                ("alpha-osm", {"alpha": -1.0 / 3.0}), ("alpha-osm", {"alpha": -0.1}))
_PHYS = ("physical.masses_kg=[151.0]", "physical.springs_N_mm=[290.0, 317.0]",
         "physical.spring_damping_N_s_m=10.0")


def _f(x, fmt=".2f") -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "–"
    return format(x, fmt)


def _md(header: list[str], rows: list[list[str]]) -> str:
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(out)


def load_or_run(name: str, quick: bool, cache: Path | None) -> list:
    """Results of study ``name`` from ``cache/<name>.pkl`` or a fresh Dask run."""
    path = None if cache is None else cache / f"{name}{'-quick' if quick else ''}.pkl"
    if path is not None and path.exists():
        with path.open("rb") as fh:
            return pickle.load(fh)
    res = c6.run_study(name, quick=quick)
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        with path.open("wb") as fh:
            pickle.dump(res, fh)
    return res


def hybrid_rows(results: list, scenario: str) -> list[dict]:
    """One dict per run: comparisons against both references."""
    rows = []
    for r in results:
        nominal = c6.compare(r, c6.reference_for(r, scenario))
        actual = (c6.compare(r, c6.reference_from_base(r, scenario))
                  if r.base_m.size > 2 else nominal)
        rows.append({"run": r, "nominal": nominal, "actual": actual})
    return rows


def mdof10_tables(results: list, dof_results: list | None = None) -> str:
    """The mdof10 comparison and its CPU times (Table 6.3 layout).

    The vlab CPU columns come from the DOF-scaling study's 10-DOF runs
    (thread CPU time, no rig: what the tasks themselves cost) when given;
    the wall-clock task times inside the rig runs are shown beside them.
    """
    rows = hybrid_rows(results, "mdof10")
    dof10 = {r.scheme: r for r in dof_results or [] if r.n_dof == 10}
    modes = sorted({m for row in rows for m in row["actual"].shifts})
    head = ["scheme", "plant", "status", "error vs ref. (nominal input) %",
            "error vs ref. (actual base) %", "peak error %", "period change %",
            *[f"shift {m:.2f} Hz %" for m in modes], "mean crit %"]
    body = []
    for row in rows:
        r, a, n = row["run"], row["actual"], row["nominal"]
        body.append([r.scheme, r.plant, r.status, _f(n.rel_error_pct), _f(a.rel_error_pct),
                     _f(a.peak_error_pct), _f(a.period_change_pct, "+.3f"),
                     *[_f(100 * a.shifts.get(m, math.nan), "+.3f") for m in modes],
                     _f(r.mean_crit)])
    cpu_head = ["scheme", "vlab sub-step (us)", "vlab main-step (us)",
                "in the rig run: sub / main (us, wall)", "DSP model sub-step",
                "DSP model main-step", "reference sub-step", "reference main-step"]
    from vlab.hybrid.taskcost import DSPCost

    dsp = DSPCost()
    cpu = []
    for row in rows:
        r = row["run"]
        if r.plant != "mujoco":
            continue
        tm = dsp.timing(r.scheme, 10)
        ref = TABLE_6_3.get(r.scheme, ("(not tested)", ""))
        d = dof10.get(r.scheme)
        cpu.append([r.scheme, _f(d.sub_cpu_us_mean if d else None, ".1f"),
                    _f(d.main_cpu_us_median if d else None, ".0f"),
                    f"{_f(r.sub_step_cpu_us, '.1f')} / {_f(r.main_step_cpu_us, '.0f')}",
                    _f(1e6 * tm.sub_cpu_s, ".1f"), _f(1e6 * tm.turnaround_s, ".0f"),
                    str(ref[0]), str(ref[1])])
    return ("### mdof10, T = 5 ms: interface response (m10) against the reference\n\n"
            "Error: 100 RMS(x - x_ref)/RMS(x_ref) at the main steps; period change: "
            "-100 x mean relative shift of the spectral peaks of modes 2-6 "
            "(> 0 elongation, < 0 shrinkage).\n\n" + _md(head, body)
            + "\n\n### mdof10 CPU times (Table 6.3 layout)\n\n" + _md(cpu_head, cpu))


def mdof50_table(results: list) -> str:
    rows = hybrid_rows(results, "mdof50")
    head = ["scheme", "T (ms)", "status", "abort", "error vs ref. (actual base) %",
            "peak error %", "5-10 Hz energy / ref.", "mean crit %", "rms crit %",
            "delay estimate end (ms)", "vlab main-step CPU (us)"]
    body = []
    for row in rows:
        r, a = row["run"], row["actual"]
        why = "" if r.abort_reason is None else f"{r.abort_reason} at {r.sim_duration_s:.2f} s"
        body.append([r.scheme, f"{r.main_step_ms:g}", r.status, why, _f(a.rel_error_pct),
                     _f(a.peak_error_pct), _f(a.band_ratio_5_10, ".3f"), _f(r.mean_crit),
                     _f(r.rms_crit), _f(r.delay_final_ms), _f(r.main_step_cpu_us, ".0f")])
    return ("### mdof50 on the rig (modified Darby + Laguerre)\n\n" + _md(head, body))


def mdof50_loop_table() -> str:
    """Spectral radius of the linear mdof50 hybrid loop (:func:`c6.loop_spectral_radius`).

    Rows: each scheme with the cubic sub-step generator of Eq. (6.1)-(6.3)
    and a perfect transfer system, then the variants that isolate the cause
    (straight-line interpolation, massless physical spring, a residual
    actuator lag, more bearing damping on the physical mass).
    """
    def cell(s, T, kw, **opt):
        r = c6.loop_spectral_radius(s, T * 1e-3, **kw, **opt)
        return f"{r.rho:.4f} ({r.frequency_hz:.1f} Hz)"

    def name(s, kw):
        return s + (f" (alpha = {kw['alpha']:.3g})" if "alpha" in kw else "")

    variants = [
        ("cubic Eq. 6.1-6.3, perfect transfer", {}),
        ("straight-line interpolation", {"generator": "linear"}),
        ("massless spring 151.4 N/mm", {"overrides": ("physical.masses_kg=[]",
                                                      "physical.springs_N_mm=[151.4]")}),
        ("cubic + 1 ms actuator lag", {"lag_s": 1e-3}),
        ("cubic, bearing damping 500 N s/m", {"overrides": (
            *_PHYS, "physical.absolute_damping_N_s_m=500.0")}),
        ("cubic, bearing damping 1200 N s/m", {"overrides": (
            *_PHYS, "physical.absolute_damping_N_s_m=1200.0")}),
    ]
    head = ["scheme", "loop", *[f"T = {T:g} ms" for T in LOOP_STEPS_MS]]
    body = []
    for s, kw in LOOP_SCHEMES:
        for i, (label, opt) in enumerate(variants):
            if i and s == "newmark-explicit":
                continue
            body.append([name(s, kw) if i == 0 else "", label,
                         *[cell(s, T, kw, **opt) for T in LOOP_STEPS_MS]])
    return ("### mdof50: spectral radius of the linear hybrid loop (principal mode)\n\n"
            "50-DOF chain (linear, K0) + 151 kg between 290/317 N/mm, force measured at the "
            "main points; > 1 is unstable.\n\n" + _md(head, body))


def dof_table(results: list) -> str:
    by = {(r.scheme, r.n_dof): r for r in results}
    schemes = list(dict.fromkeys(r.scheme for r in results))
    ns = sorted({r.n_dof for r in results})
    head = ["scheme", "quantity", *[str(n) for n in ns]]
    body = []

    def cell(s, n, fn):
        r = by.get((s, n))
        return "–" if r is None else fn(r)

    def measured_extrap(r):
        if r.status != "completed":
            return "overrun"
        return f"{r.extrapolated_median:g} ({r.extrapolated_max})"

    def dsp_extrap(r):
        m = r.dsp_model
        if m["overrun"] is not None:
            return "overrun" + ("" if r.dsp_run_status == "aborted" else " (run not aborted!)")
        return f"{m['extrapolated']} / {r.dsp_run_extrapolated}"

    for s in schemes:
        tab = TABLE_6_4.get(s)
        body += [
            [s, "vlab sub-step task (us)", *[cell(s, n, lambda r: _f(r.sub_cpu_us_mean, ".1f"))
                                             for n in ns]],
            ["", "vlab main-step task, median (us)",
             *[cell(s, n, lambda r: _f(r.main_cpu_us_median, ".0f")) for n in ns]],
            ["", "vlab turnaround, median (us)",
             *[cell(s, n, lambda r: _f(r.turnaround_us_median, ".0f")) for n in ns]],
            ["", "vlab extrapolated sub-steps, median (max)",
             *[cell(s, n, measured_extrap) for n in ns]],
            ["", "DSP model sub-step (us)",
             *[cell(s, n, lambda r: _f(r.dsp_model["sub_us"], ".1f")) for n in ns]],
            ["", "DSP model turnaround (us)",
             *[cell(s, n, lambda r: _f(r.dsp_model["turnaround_us"], ".0f")) for n in ns]],
            ["", "DSP extrapolated (model / executive run)",
             *[cell(s, n, dsp_extrap) for n in ns]],
        ]
        if tab is not None:
            def ref(v):
                return "overrun" if v is None else str(v)
            idx = {n: TABLE_6_4_NDOF.index(n) for n in ns if n in TABLE_6_4_NDOF}
            body.append(["", "reference main-step / extrapolated",
                         *[f"{ref(tab[1][idx[n]])} / {ref(tab[2][idx[n]])}" if n in idx else "–"
                           for n in ns]])
    overruns = [f"{r.label}: {r.abort_reason}" for r in results if r.status != "completed"]
    note = ("\n\nvlab (measured) overruns: " + ("; ".join(overruns) if overruns else "none"))
    return ("### DOF scaling, T = 5 ms, t = 0.2 ms (Table 6.4 layout)\n\n"
            + _md(head, body) + note)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--study", choices=(*STUDY_NAMES, "mdof50-loop", "all"), default="all")
    ap.add_argument("--quick", action="store_true", help="short runs (test-suite lengths)")
    ap.add_argument("--cache", type=Path, default=None, help="directory of cached results")
    args = ap.parse_args(argv)
    if args.study == "mdof50-loop":
        print(mdof50_loop_table())
        return 0
    names = STUDY_NAMES if args.study == "all" else (args.study,)
    printers = {"mdof10": mdof10_tables, "mdof50": mdof50_table, "dof-scaling": dof_table}
    done: dict[str, list] = {}
    for name in ("dof-scaling", *[n for n in names if n != "dof-scaling"]):
        if name in names:
            done[name] = load_or_run(name, args.quick, args.cache)
    for name in names:
        if name == "mdof10":
            print(mdof10_tables(done[name], done.get("dof-scaling")))
        else:
            print(printers[name](done[name]))
        print()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
