"""Visualisation: Rerun recordings and HTML reports of runs.

Reads run data only (in memory; run folders are read by :mod:`vlab.runs`);
no layer below the run-folder layer imports this package.
See ``docs/visualisation.md``.
"""

from vlab.viz.recording import write_recording
from vlab.viz.report import write_overlay, write_report

__all__ = ["write_recording", "write_report", "write_overlay"]
