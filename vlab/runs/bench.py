"""``vlab bench``: what a run costs, where the time goes, and the physics share.

For each standard scenario (:data:`STANDARD`), in a fresh process of its
own (so that its peak memory and start-up are its own): a warm-up run, then
``repeat`` timed runs with recording off (wall time of the run loop, as
``summary.json``'s ``realtime_factor``), then one *profiled* run whose
components are wrapped by timers:

* ``compensation``: the sub-step generators, the predictor and an outer loop;
* ``numerical``: the integrator's target, completion and sub-step targets;
* ``actuator_inner_loop``: the plant's sub-step minus the physics;
* ``physics``: ``mj_step`` -- physics steps of the run times the cost of one
  ``mj_step`` on the rig (measured on a copy of its end state, stepped from
  compiled code so that no Python overhead is counted);
* ``bookkeeping``: the rest of the loop (executive, records, checks).

The split is scaled to the unprofiled wall time.  The *physics share* (time
in ``mj_step`` / loop wall time) is a ratio that holds on a loaded machine,
unlike an absolute time.
"""

from __future__ import annotations

import json
import os
import resource
import statistics
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from typing import Any

__all__ = ["PARTS", "STANDARD", "bench_in_process", "bench_scenario", "format_table",
           "mj_step_cost_us", "sweep_throughput"]

#: the standard scenarios and their overrides (``column-elcentro`` and ``mdof50-rig`` at
#: their 10 ms / 5 ms main steps; ``rths-benchmark`` at its 4096 Hz sub-step, one plant)
STANDARD: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("test-a", ()), ("test-b", ()), ("test-c", ()), ("mdof10", ()), ("mdof50-rig", ()),
    ("column-elcentro", ()), ("rths-benchmark", ()),
)

#: the parts of a sub-step's wall time
PARTS = ("compensation", "actuator_inner_loop", "physics", "numerical", "bookkeeping")


class _Timer:
    """Accumulated wall seconds per part, and wrappers that add to them."""

    def __init__(self) -> None:
        self.s = dict.fromkeys(PARTS, 0.0)
        self.s["plant"] = 0.0

    def wrap(self, part: str, fn: Callable) -> Callable:
        clock, acc = time.perf_counter, self.s

        def timed(*args, **kwargs):
            t0 = clock()
            try:
                return fn(*args, **kwargs)
            finally:
                acc[part] += clock() - t0

        return timed


def _instrument(exp, timer: _Timer) -> Callable[[], None]:
    """Wrap the executive's integrator, plant and compensation with the timer; returns the undo.

    The executive builds its generators during the run, through
    ``vlab.hybrid.executive.make_generator``, which is wrapped until the undo.
    """
    import vlab.hybrid.executive as ex_mod

    ex = exp.executive
    for name in ("target", "complete", "substep_target", "start"):
        if hasattr(ex.integ, name):
            setattr(ex.integ, name, timer.wrap("numerical", getattr(ex.integ, name)))
    ex.plant.advance = timer.wrap("plant", ex.plant.advance)
    if hasattr(ex.plant, "advance_many"):  # the batched sub-steps of the compiled plant
        ex.plant.advance_many = timer.wrap("plant", ex.plant.advance_many)
    make_generator = ex_mod.make_generator
    compensators = ex._compensators

    def generators(*args, **kwargs):
        gen = make_generator(*args, **kwargs)
        gen.next = timer.wrap("compensation", gen.next)
        gen.push = timer.wrap("compensation", gen.push)
        return gen

    def wrapped_compensators(d0):
        pred, est, outer = compensators(d0)
        for name in ("command", "substep"):
            setattr(pred, name, timer.wrap("compensation", getattr(pred, name)))
        if outer is not None:
            outer.modify = timer.wrap("compensation", outer.modify)
        return pred, est, outer

    ex_mod.make_generator = generators
    ex._compensators = wrapped_compensators

    def undo() -> None:
        ex_mod.make_generator = make_generator

    return undo


def mj_step_cost_us(plant, n_steps: int = 20000) -> tuple[float, str]:
    """Microseconds per ``mj_step`` of the plant's rig, and how it was stepped.

    Steps a copy of the rig's current state with the controls held: from
    compiled code when the kernels are available (``"compiled"``: the cost of
    the physics alone), else from a Python loop (``"python"``, which includes
    the binding's call overhead).
    """
    import mujoco

    from vlab.transfer.kernel import compiled_sub_step, step_many

    m, d = plant.model, mujoco.MjData(plant.model)
    mujoco.mj_copyData(d, m, plant.data)
    kernel, step = compiled_sub_step()
    if kernel is not None:
        step_many(step, m._address, d._address, 100)
        t0 = time.perf_counter()
        step_many(step, m._address, d._address, n_steps)
        return 1e6 * (time.perf_counter() - t0) / n_steps, "compiled"
    t0 = time.perf_counter()
    for _ in range(n_steps):
        mujoco.mj_step(m, d)
    return 1e6 * (time.perf_counter() - t0) / n_steps, "python"


def bench_in_process(name: str, overrides: Sequence[str] = (), *, duration_s: float = 10.0,
                     repeat: int = 3) -> dict[str, Any]:
    """Benchmark one scenario in this process (see the module docstring); a JSON-ready dict."""
    from vlab.scenarios import load_scenario
    from vlab.scenarios.build import build_experiment

    def build():
        sc = load_scenario(name, [*overrides, f"duration_s={duration_s!r}"])
        return build_experiment(sc)

    warm = build()
    warm.executive.run(min(1.0, duration_s))
    walls = []
    for _ in range(repeat):
        exp = build()
        res = exp.executive.run(exp.duration_s)
        walls.append(res.wall_s)
    exp, timer = build(), _Timer()
    undo = _instrument(exp, timer)
    try:
        prof = exp.executive.run(exp.duration_s)
    finally:
        undo()
    plant = exp.executive.plant
    n_sub = max(res.time_s.size, 1)
    wall = statistics.median(walls)
    out: dict[str, Any] = {
        "scenario": name, "overrides": list(overrides), "status": res.status,
        "simulated_s": float(res.time_s[-1]) if res.time_s.size else 0.0,
        "sub_steps": int(res.time_s.size), "sub_step_ms": exp.clocks.sub_step_s * 1e3,
        "wall_s_median": wall, "wall_s_min": min(walls), "wall_s_max": max(walls),
        "kernels": getattr(plant, "kernels", None),
    }
    out["realtime_factor_median"] = out["simulated_s"] / wall
    out["realtime_factor_best"] = out["simulated_s"] / min(walls)
    scale = wall / max(prof.wall_s, 1e-12)  # profiled -> unprofiled wall time
    s = timer.s
    physics_s, out["mj_step_us"], out["mj_step_measured"] = 0.0, None, None
    if hasattr(plant, "model") and hasattr(plant, "_per_sub"):
        us, how = mj_step_cost_us(plant)
        out["mj_step_us"], out["mj_step_measured"] = us, how
        physics_s = 1e-6 * us * plant._per_sub * res.time_s.size
    parts = {"compensation": s["compensation"] * scale, "numerical": s["numerical"] * scale,
             "physics": physics_s,
             "actuator_inner_loop": max(s["plant"] * scale - physics_s, 0.0)}
    parts["bookkeeping"] = max(wall - sum(parts.values()), 0.0)
    out["per_sub_step_us"] = {k: 1e6 * parts[k] / n_sub for k in PARTS}
    out["us_per_sub_step"] = 1e6 * wall / n_sub
    out["physics_share"] = physics_s / wall if physics_s else None
    out["peak_rss_MB"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return out


def bench_scenario(name: str, overrides: Sequence[str] = (), *, duration_s: float = 10.0,
                   repeat: int = 3) -> dict[str, Any]:
    """:func:`bench_in_process` in a fresh Python process, plus its start-up time.

    ``startup_s``: from launching ``vlab run``'s code path (a new interpreter
    importing vlab and building the scenario) to its first sub-step.
    """
    cmd = [sys.executable, "-m", "vlab.runs.bench", name, *overrides, "--duration",
           repr(duration_s), "--repeat", str(repeat)]
    t0 = time.time()
    proc = subprocess.run(cmd, capture_output=True, text=True, env=_child_env())
    if proc.returncode != 0:
        tail = (proc.stderr.strip().splitlines() or ["no output"])[-1]
        return {"scenario": name, "overrides": list(overrides), "status": "failed",
                "error": tail}
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    out["startup_s"] = out.pop("first_step_epoch_s") - t0
    return out


def _child_env() -> dict[str, str]:
    env = dict(os.environ)
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        env.setdefault(var, "1")
    return env


def _first_step_epoch(name: str, overrides: Sequence[str]) -> float:
    """Epoch time of the first sub-step of a fresh build (the start-up of a run)."""
    from vlab.scenarios import load_scenario
    from vlab.scenarios.build import build_experiment

    exp = build_experiment(load_scenario(name, [*overrides, "duration_s=0.05"]))
    plant, seen = exp.executive.plant, []

    def noting(fn):
        def first(*a):
            if not seen:
                seen.append(time.time())
            return fn(*a)
        return first

    for name in ("advance", "advance_many"):
        if hasattr(plant, name):
            setattr(plant, name, noting(getattr(plant, name)))
    exp.executive.run(exp.duration_s)
    return seen[0]


def sweep_throughput(n_runs: int = 8, duration_s: float = 10.0, scenario: str = "test-a",
                     scheduler: str | None = None, workers: int | None = None) -> dict:
    """Runs per minute of ``n_runs`` runs of ``scenario`` on the sweep runner (all cores)."""
    import tempfile

    from vlab.runs.sweep import Job, Sweep

    with tempfile.TemporaryDirectory() as tmp, Sweep(scheduler, workers) as sweep:
        jobs = [Job(scenario, (f"duration_s={duration_s!r}",
                               f"compensation.delay_ms={0.1 * i:.1f}"), f"{tmp}/r{i}",
                    report=False) for i in range(n_runs)]
        t0 = time.perf_counter()
        results = sweep.run(jobs)
        wall = time.perf_counter() - t0
        n_workers = sweep.n_workers
    done = sum(r.summary.get("status") in ("completed", "aborted") for r in results)
    return {"scenario": scenario, "runs": n_runs, "finished": done, "duration_s": duration_s,
            "workers": n_workers, "wall_s": wall, "runs_per_minute": 60.0 * n_runs / wall,
            "simulated_s_per_wall_s": n_runs * duration_s / wall}


def format_table(rows: Sequence[dict]) -> str:
    """The markdown table of ``docs/performance.md``."""
    head = ("| scenario | sub-step ms | RTF median (best) | wall s median [min-max] | "
            "us/sub-step: comp / act+loop / physics / numerical / other | mj_step us | "
            "physics share | peak MB | start-up s |")
    lines = [head, "|" + "---|" * 9]
    for r in rows:
        if r.get("status") == "failed":
            lines.append(f"| `{r['scenario']}` | failed: {r['error']} |" + " |" * 7)
            continue
        p = r["per_sub_step_us"]
        split = " / ".join(f"{p[k]:.1f}" for k in PARTS)
        share = "n/a" if r["physics_share"] is None else f"{100 * r['physics_share']:.0f} %"
        mj = "n/a" if r["mj_step_us"] is None else f"{r['mj_step_us']:.2f}"
        lines.append(
            f"| `{r['scenario']}` | {r['sub_step_ms']:g} | {r['realtime_factor_median']:.1f} "
            f"({r['realtime_factor_best']:.1f}) | {r['wall_s_median']:.2f} "
            f"[{r['wall_s_min']:.2f}-{r['wall_s_max']:.2f}] | {split} | {mj} | {share} | "
            f"{r['peak_rss_MB']:.0f} | {r.get('startup_s', float('nan')):.2f} |")
    return "\n".join(lines)


def _child(argv: Sequence[str]) -> None:
    """``python -m vlab.runs.bench NAME [KEY=VALUE ...] --duration S --repeat N``: one JSON line."""
    import argparse

    ap = argparse.ArgumentParser()
    ap.add_argument("name")
    ap.add_argument("overrides", nargs="*")
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args(argv)
    first = _first_step_epoch(a.name, a.overrides)
    out = bench_in_process(a.name, a.overrides, duration_s=a.duration, repeat=a.repeat)
    out["first_step_epoch_s"] = first
    sys.stdout.write(json.dumps(out) + "\n")


if __name__ == "__main__":
    _child(sys.argv[1:])
