"""vlab: a virtual laboratory for real-time hybrid simulation (RTHS).

Layers (dependencies point down the list only): ``vlab.core`` (shared
types), ``vlab.numerical`` (numerical substructure), ``vlab.rigs`` (MuJoCo
physical substructures), ``vlab.transfer`` (actuators and plants),
``vlab.compensation``, ``vlab.hybrid`` (the executive), ``vlab.analysis``,
``vlab.scenarios``, ``vlab.discrepancy``, ``vlab.viz``, ``vlab.runs`` (the run
folder), ``vlab.studies`` and ``vlab.cli`` (docs/architecture.md; checked by
``tests/test_layers.py``).
"""

__all__ = ["__version__"]

__version__ = "0.1.0"
