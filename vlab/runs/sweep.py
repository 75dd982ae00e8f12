"""The sweep runner: many scenario runs (or any function over cases) on ``dask.distributed``.

One :class:`Sweep` is one Dask cluster for the lifetime of a ``with`` block:

* by default a :class:`distributed.LocalCluster` of worker *processes*, one
  per core, one thread each (a run is one single-threaded real-time loop, so
  a second thread in a worker would only share its core);
* ``scheduler="tcp://host:port"``: a :class:`distributed.Client` connected to
  a cluster already running (``dask scheduler`` + ``dask worker ...`` on
  any machines that see the same files); an unreachable address is a
  :class:`~vlab.core.errors.ScenarioError` within :data:`CONNECT_TIMEOUT_S`;
* ``scheduler="synchronous"``: every case in this process, in order (tests,
  debugging).

:meth:`Sweep.run` runs :class:`Job` s -- one scenario run each, with its own
overrides and run folder -- and *resumes*: a job whose folder already holds
a complete run of the same overrides (:func:`vlab.runs.read_run` reads it,
its ``scenario.toml`` has the job's values) is not run again.
:meth:`Sweep.map` maps any picklable function over cases (the studies of
:mod:`vlab.studies` use it); results come back in the order of the cases.

Runs are deterministic given the scenario and its overrides (the executive
has no random input and, with the default ``tasks.cost_model = "none"``, no
wall-clock input), so a result does not depend on the worker that ran it:
``tests/runs/test_sweep.py`` checks it between a local and an external
cluster.
"""

from __future__ import annotations

import logging
import os
import socket
import sys
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import Any
from urllib.parse import urlsplit

from vlab.core.errors import ScenarioError
from vlab.runs.folder import read_run

__all__ = ["CONNECT_TIMEOUT_S", "Job", "JobResult", "Sweep", "complete_run", "folder_name",
           "map_cases", "run_job", "run_many"]

#: seconds to wait for an external scheduler before giving up
CONNECT_TIMEOUT_S = 10.0

#: the local scheduler names the studies used with ``dask.compute`` (kept as aliases)
_LOCAL = {None: True, "processes": True, "threads": False}


@dataclass(frozen=True)
class Job:
    """One scenario run of a sweep.

    Attributes
    ----------
    scenario : str
        Scenario name or TOML path.
    overrides : tuple of str
        ``KEY=VALUE`` overrides (``--set``).
    folder : str
        Its run folder.
    record : bool
        Write ``recording.rrd`` (off by default in sweeps).
    report : bool
        Write the run's ``report.html``.
    """

    scenario: str
    overrides: tuple[str, ...]
    folder: str
    record: bool = False
    report: bool = True


@dataclass(frozen=True)
class JobResult:
    """What one job gave: its folder, ``summary.json`` and whether it was reused (resume)."""

    job: Job
    summary: dict
    reused: bool


def complete_run(job: Job) -> dict | None:
    """``summary.json`` of the job's folder when it holds a complete run of the job, else None.

    Complete: :func:`~vlab.runs.folder.read_run` reads it (``summary.json``,
    written last, and ``timeseries.npz`` are there), its ``scenario.toml``
    has every override's value, and it has the ``recording.rrd`` and
    ``report.html`` the job asks for.
    """
    from vlab.scenarios.loader import parse_set

    try:
        rec = read_run(job.folder, arrays=())
    except (ScenarioError, OSError, ValueError):
        return None
    wanted = [("recording.rrd", job.record), ("report.html", job.report)]
    if any(want and not (rec.folder / name).is_file() for name, want in wanted):
        return None
    values = rec.scenario_values
    for item in job.overrides:
        key, value = parse_set(item)
        if key in values and values[key] != value:
            return None
    return rec.summary


def run_job(job: Job) -> dict:
    """Run one job (in whatever process calls it) and return its ``summary.json``."""
    from vlab.runs.run import run_scenario

    _, summary = run_scenario(job.scenario, list(job.overrides), job.folder, record=job.record,
                              quiet=True, report=job.report, force=True)
    return summary


class _Counter:
    """A plain-text counter of finished cases on stderr (``sweep: 3/10 finished``)."""

    def __init__(self, total: int, enabled: bool, reused: int = 0):
        self.total, self.done, self.reused, self.enabled = total, reused, reused, enabled
        self.tick(0)

    def tick(self, n: int = 1) -> None:
        self.done += n
        if self.enabled:
            extra = f" ({self.reused} reused)" if self.reused else ""
            sys.stderr.write(f"\rsweep: {self.done}/{self.total} finished{extra}")
            if self.done >= self.total:
                sys.stderr.write("\n")
            sys.stderr.flush()


def _check_address(address: str) -> tuple[str, int]:
    """``(host, port)`` of a ``tcp://host:port`` address, reachable by a plain socket."""
    parts = urlsplit(address if "://" in address else f"tcp://{address}")
    try:
        host, port = parts.hostname, parts.port
    except ValueError:
        host, port = None, None
    if parts.scheme not in ("tcp", "tls") or not host or port is None:
        raise ScenarioError("--scheduler", address, "expected tcp://HOST:PORT")
    try:
        socket.create_connection((host, port), timeout=CONNECT_TIMEOUT_S).close()
    except OSError as exc:
        raise ScenarioError("--scheduler", address,
                            f"cannot connect to a Dask scheduler there ({exc})") from None
    return host, port


class Sweep:
    """A Dask cluster for a ``with`` block: :meth:`run` jobs or :meth:`map` cases on it.

    Parameters
    ----------
    scheduler : str, optional
        ``None`` or ``"processes"`` (a local cluster of processes),
        ``"threads"`` (a local cluster of threads in this process),
        ``"synchronous"`` (no cluster: in this process, in order) or the
        address of a running scheduler (``tcp://host:port``).
    workers : int, optional
        Local workers (default: one per core); ignored for an external
        scheduler, whose workers are what it has.
    progress : bool
        Print the count of finished cases on stderr.

    Raises
    ------
    ScenarioError
        ``--workers`` < 1; ``--scheduler`` malformed or unreachable.
    """

    def __init__(self, scheduler: str | None = None, workers: int | None = None,
                 progress: bool = False):
        if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                    or workers < 1):
            raise ScenarioError("--workers", workers, "must be a whole number >= 1")
        self.scheduler, self.workers, self.progress = scheduler, workers, progress
        self.client = None
        self._cluster = None
        if scheduler not in _LOCAL and scheduler != "synchronous":
            _check_address(scheduler)

    def __enter__(self) -> Sweep:
        if self.scheduler == "synchronous":
            return self
        from distributed import Client, LocalCluster

        if self.scheduler in _LOCAL:
            n = self.workers or os.cpu_count() or 1
            self._cluster = LocalCluster(n_workers=n, threads_per_worker=1,
                                         processes=_LOCAL[self.scheduler],
                                         dashboard_address=":0", memory_limit=0,
                                         silence_logs=logging.ERROR)
            self.client = Client(self._cluster)
        else:
            try:
                self.client = Client(self.scheduler, timeout=f"{CONNECT_TIMEOUT_S}s")
            except (OSError, TimeoutError) as exc:
                raise ScenarioError("--scheduler", self.scheduler,
                                    f"cannot connect to a Dask scheduler there ({exc})") from None
        return self

    def __exit__(self, *exc) -> None:
        if self.client is not None:
            self.client.close()
        if self._cluster is not None:
            self._cluster.close()
        self.client = self._cluster = None

    @property
    def n_workers(self) -> int:
        """Workers available now (1 for ``synchronous``)."""
        if self.client is None:
            return 1
        return max(1, len(self.client.scheduler_info(n_workers=-1).get("workers", {})))

    def map(self, fn: Callable[..., Any], cases: Iterable[Any], *args: Any,
            _counter: _Counter | None = None) -> list:
        """``[fn(case, *args) for case in cases]`` on the cluster, in the order of ``cases``."""
        cases = list(cases)
        counter = _counter or _Counter(len(cases), self.progress)
        if self.client is None:
            out = []
            for c in cases:
                out.append(fn(c, *args))
                counter.tick()
            return out
        from distributed import as_completed

        futures = [self.client.submit(fn, c, *args, pure=False) for c in cases]
        for _ in as_completed(futures):
            counter.tick()
        return self.client.gather(futures)

    def run(self, jobs: Sequence[Job]) -> list[JobResult]:
        """Run the jobs not already complete in their folders; results in the order of ``jobs``."""
        jobs = list(jobs)
        done = [complete_run(j) for j in jobs]
        todo = [j for j, s in zip(jobs, done, strict=True) if s is None]
        reused = len(jobs) - len(todo)
        counter = _Counter(len(jobs), self.progress, reused=reused)
        fresh = iter(self.map(run_job, todo, _counter=counter)) if todo else iter(())
        return [JobResult(j, s, True) if s is not None else JobResult(j, next(fresh), False)
                for j, s in zip(jobs, done, strict=True)]


def run_many(jobs: Sequence[Job], *, scheduler: str | None = None, workers: int | None = None,
             progress: bool = False) -> list[JobResult]:
    """Run scenario jobs on one cluster for the call (:meth:`Sweep.run`)."""
    with Sweep(scheduler, workers, progress) as sweep:
        return sweep.run(jobs)


def map_cases(fn: Callable[..., Any], cases: Iterable[Any], *args: Any,
              scheduler: str | None = None, workers: int | None = None,
              progress: bool = False) -> list:
    """``[fn(case, *args) ...]`` on one cluster for the call (:meth:`Sweep.map`)."""
    with Sweep(scheduler, workers, progress) as sweep:
        return sweep.map(fn, cases, *args)


def folder_name(key: str, value: float) -> str:
    """``<key>=<value>``, the run folder of one value of a swept key."""
    return f"{key}={value:.6g}"

