"""The model-discrepancy workflow (docs/discrepancy.md; thesis sections 3.2.5 and 5.3.3).

Replay a lab record through the digital twin, localise the disagreement,
name the missing effect, fit it, add it, and show the gap shrink.

Modules: :mod:`~vlab.discrepancy.data` (CSV loading and validation),
:mod:`~vlab.discrepancy.twin` (twin and replay),
:mod:`~vlab.discrepancy.localise` (gap, residual maps, missing forces),
:mod:`~vlab.discrepancy.candidates` (effect vocabulary, screening),
:mod:`~vlab.discrepancy.driver` (the loop written once: settings, selection, results),
:mod:`~vlab.discrepancy.workflow` (the carriage twin's screening, fits and polish),
:mod:`~vlab.discrepancy.report` (findings.json, report.html, model.toml),
:mod:`~vlab.discrepancy.twins` (the registry of twins, :data:`TWINS`, and
:func:`run_discrepancy`, the command below its argument parsing).
"""

from vlab.discrepancy.data import Measured, load_measured
from vlab.discrepancy.twin import Effect, Twin, replay
from vlab.discrepancy.twins import TWINS, run_discrepancy
from vlab.discrepancy.workflow import Result, Settings, run_workflow

__all__ = ["TWINS", "Effect", "Measured", "Result", "Settings", "Twin", "load_measured",
           "replay", "run_discrepancy", "run_workflow"]
