"""Scenarios: TOML files, overrides, validation and experiment building.

The names below are imported on first use, so that ``python -m
vlab.scenarios.schema --markdown`` runs the schema module once.
"""

from __future__ import annotations

import importlib
from typing import Any

__all__ = ["SCHEMA", "Scenario", "list_scenarios", "load_scenario"]


def __getattr__(name: str) -> Any:
    if name in __all__:
        return getattr(importlib.import_module("vlab.scenarios.loader"), name)
    raise AttributeError(f"module 'vlab.scenarios' has no attribute {name!r}")
