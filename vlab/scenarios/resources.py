"""What a run will need, checked before anything is allocated.

A scenario can ask for more than the machine has (``duration_s = 1e9``, a
100 000-DOF chain): the records of a run are allocated up front, so the
need is estimated from the clocks and the model size and refused with a
message naming the key, instead of a ``MemoryError`` deep inside numpy.
"""

from __future__ import annotations

import os

from vlab.core.errors import ScenarioError

__all__ = ["RECORDS_PER_CHANNEL", "available_memory_bytes", "check_memory", "run_bytes"]

#: sub-step arrays recorded per interface channel (d_des, d_com, d_act, force,
#: delay and amplitude estimates, and room for controller gains and the report's copies)
RECORDS_PER_CHANNEL = 12
#: dense (n_dof x n_dof) matrices an integrator holds (M, C, K and its operators)
MATRICES = 8


def available_memory_bytes() -> int:
    """Memory the machine can give a run now (``MemAvailable``, else the physical memory)."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (OSError, ValueError):
        return 8 * 1024**3


def run_bytes(n_sub: float, n_main: float, n_dof: int, n_interface: int) -> float:
    """Bytes a run's records and matrices take (float64), as a float (no overflow).

    Parameters
    ----------
    n_sub, n_main : float
        Sub-steps and main steps of the run.
    n_dof, n_interface : int
        Numerical DOFs and interface channels.
    """
    per_sub = 8.0 * (1 + RECORDS_PER_CHANNEL * max(n_interface, 1))
    per_main = 8.0 * 3 * (n_dof + 1)
    return n_sub * per_sub + n_main * per_main + 8.0 * MATRICES * float(n_dof) ** 2


def check_memory(key: str, value: object, need_bytes: float) -> None:
    """Refuse a run needing more than half the memory available now.

    Raises
    ------
    ScenarioError
        ``key`` = ``value``, with the need and what the machine has, in GiB.
    """
    have = available_memory_bytes()
    if need_bytes > 0.5 * have:
        raise ScenarioError(key, value, f"the run would need about {need_bytes / 1024**3:.3g} GiB "
                            f"of memory; this machine has {have / 1024**3:.1f} GiB available")
