"""The run-folder layer: run a scenario, write and read its run folder.

Below the command line (:mod:`vlab.cli` parses arguments and calls these)
and the studies (sets of runs), above the scenario, analysis and
visualisation layers it combines.

* :func:`run_scenario` -- build the experiment, run it, write the folder;
* :func:`write_run` / :func:`read_run` -> :class:`RunRecord` -- the folder
  itself (``summary.json``, ``timeseries.npz``, ``scenario.toml``,
  ``recording.rrd``, ``report.html``), never half-written
  (:mod:`vlab.runs.folder`); :func:`staged_folder` builds any output folder
  the same way (hidden sibling, one ``os.replace``);
* :mod:`vlab.runs.sweep` -- many runs on a ``dask.distributed`` cluster,
  resumed (``vlab margins``, the studies);
* :func:`report_run_dir`, :func:`write_compare` -- the HTML reports of run
  folders (``vlab report``, ``vlab compare DIR ...``);
* :mod:`vlab.runs.signals` -- command/response pairs of a run or file for
  the section 4.3 characterisation (``vlab characterise``).
"""

from vlab.runs.folder import RUN_FILES, RunRecord, read_run, staged_folder, toml_dump, write_run
from vlab.runs.reports import load_run, report_run_dir, write_compare
from vlab.runs.run import default_folder, run_data, run_scenario

__all__ = [
    "RUN_FILES",
    "RunRecord",
    "default_folder",
    "load_run",
    "read_run",
    "report_run_dir",
    "run_data",
    "run_scenario",
    "staged_folder",
    "toml_dump",
    "write_compare",
    "write_run",
]
