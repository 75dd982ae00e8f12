"""Import direction of the vlab layers (docs/architecture.md), from the source, not sys.modules.

Every ``import`` / ``from ... import`` statement of every module under
``vlab/`` is read with :mod:`ast` (function-local and ``TYPE_CHECKING``
imports included; relative imports resolved), so a lazy import inside a
function counts the same as one at the top.  Imports by string
(``importlib.import_module("...")``) are not seen.

The layer order, lowest first (a layer imports only layers below it):

core < numerical < rigs < transfer < compensation < hybrid < analysis
< scenarios < discrepancy < viz < runs < margins < studies < cli

Where this deviates from the table of docs/architecture.md and why:

* ``discrepancy`` sits above ``scenarios`` (the twins read a scenario's
  ``rig.*`` keys through the scenario layer) and below ``viz``.
* ``viz`` sits above the domain layers it draws (it rebuilds rigs for the
  3D replay) and below ``runs``: it takes run data in memory, the run-folder
  layer reads and writes the folders and calls it.
* ``runs`` (the run folder, :mod:`vlab.runs`) is new, below ``studies``,
  which run sets of runs through it, and ``cli``, which parses arguments
  and calls it.
* ``margins`` (stability margins, :mod:`vlab.margins`) sits above ``runs``:
  the measured margins are sets of runs (each its own run folder), the
  analytical ones build a scenario's loop; ``studies`` and ``cli`` use it.
* ``contracts`` (the checkers, ``vlab/contracts/<area>.py``) and ``data``
  (package data) are outside the order: a checker reads the layer it
  checks and that layer may call it.  They still obey the other rules.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1] / "vlab"

#: The layers, lowest first; a module of a layer imports only ``vlab.<layer>``
#: of the same or a lower rank.
LAYERS = ("core", "numerical", "rigs", "transfer", "compensation", "hybrid", "analysis",
          "scenarios", "discrepancy", "viz", "runs", "margins", "studies",
          "cli")
RANK = {name: k for k, name in enumerate(LAYERS)}

#: Subpackages outside the order (see the module docstring).
UNRANKED = {"contracts", "data"}

#: Third-party packages the numerical layer must not import.
NOT_IN_NUMERICAL = {"mujoco", "rerun"}

#: Where ``rerun`` may be imported.
RERUN_LAYERS = {"viz"}


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _imports(path: Path) -> list[tuple[int, str]]:
    """``(line, imported module)`` of every import statement of one file."""
    name = _module_name(path)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            out.append((node.lineno, mod))
            if node.module is None or node.level:  # "from . import x": x may be a module
                out += [(node.lineno, f"{mod}.{a.name}") for a in node.names]
    return out


def _layer(module: str) -> str | None:
    """``vlab.<layer>....`` -> ``<layer>``; ``vlab`` itself -> None."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 and parts[0] == "vlab" else None


def _all_imports() -> list[tuple[str, str, int, str]]:
    """``(file, importing module, line, imported module)`` over every module of vlab."""
    rows = []
    for path in sorted(ROOT.rglob("*.py")):
        rel = str(path.relative_to(ROOT.parent))
        rows += [(rel, _module_name(path), line, mod) for line, mod in _imports(path)]
    return rows


IMPORTS = _all_imports()


def _report(bad: list[tuple[str, str, int, str]], rule: str) -> str:
    lines = [f"{rule}: {len(bad)} offending import(s)"]
    lines += [f"  {f}:{line}: {who} imports {mod}" for f, who, line, mod in bad]
    return "\n".join(lines)


def test_the_scan_sees_the_known_imports():
    """The AST scan finds imports at the top and inside functions (not vacuous)."""
    seen = {(who, mod) for _, who, _, mod in IMPORTS}
    assert ("vlab.cli.run", "vlab.runs") in seen
    assert ("vlab.runs.run", "vlab.scenarios.build") in seen  # top-level import
    assert ("vlab.runs.folder", "vlab.viz") in seen  # function-local import
    assert ("vlab.viz.recording", "rerun") in seen


def test_every_subpackage_has_a_place():
    """A new subpackage of vlab must be placed in LAYERS (or UNRANKED) on purpose."""
    found = {p.name for p in ROOT.iterdir() if (p / "__init__.py").is_file()}
    assert found - set(LAYERS) - UNRANKED == set(), "place it in LAYERS of tests/test_layers.py"


def test_core_imports_nothing_of_vlab_above_it():
    bad = [r for r in IMPORTS if _layer(r[1]) == "core"
           and (r[3] == "vlab" or _layer(r[3]) not in (None, "core"))
           and r[3].split(".")[0] == "vlab"]
    assert not bad, _report(bad, "vlab.core imports a vlab module outside vlab.core")


def test_numerical_imports_no_physics_engine_rerun_or_layer_above():
    bad = [r for r in IMPORTS if _layer(r[1]) == "numerical"
           and (r[3].split(".")[0] in NOT_IN_NUMERICAL
                or (r[3].split(".")[0] == "vlab"
                    and _layer(r[3]) not in ("core", "numerical", "data")))]
    assert not bad, _report(bad, "vlab.numerical imports mujoco, rerun or a layer above it")


#: the program's entry points, above every layer (``python -m vlab``)
ENTRY_POINTS = {"vlab.__main__"}


def test_only_the_cli_imports_the_cli():
    bad = [r for r in IMPORTS if _layer(r[3]) == "cli" and _layer(r[1]) != "cli"
           and r[1] not in ENTRY_POINTS]
    assert not bad, _report(bad, "a module outside vlab/cli imports vlab.cli")


def test_only_viz_imports_rerun():
    bad = [r for r in IMPORTS if r[3].split(".")[0] == "rerun"
           and _layer(r[1]) not in RERUN_LAYERS]
    assert not bad, _report(bad, f"rerun imported outside {sorted(RERUN_LAYERS)}")


@pytest.mark.parametrize("layer", LAYERS)
def test_layer_imports_only_layers_below(layer):
    """The order of LAYERS: ``vlab.<layer>`` imports only the same or lower layers."""
    bad = [r for r in IMPORTS if _layer(r[1]) == layer and r[3].split(".")[0] == "vlab"
           and _layer(r[3]) in RANK and RANK[_layer(r[3])] > RANK[layer]]
    assert not bad, _report(bad, f"vlab.{layer} imports a layer above it in {LAYERS}")


def test_the_failure_message_names_module_and_import():
    """What a failing rule prints: the file and line, the importing module and the import."""
    msg = _report([("vlab/core/x.py", "vlab.core.x", 3, "vlab.viz")], "rule")
    assert "vlab/core/x.py:3: vlab.core.x imports vlab.viz" in msg
