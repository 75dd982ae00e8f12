"""Every scenario key and ``--set`` path stays as it was: the schema is a public contract.

``schema_keys.json`` is the key set (with the accepted value types) and the
defaults as they stood before the schema was generated from the registries
(docs/architecture.md).  Adding a key means adding it here on purpose;
a key that disappears or changes type breaks users' scenario files.
"""

import json
from pathlib import Path

from vlab.scenarios.loader import DEFAULTS, SCHEMA

SNAPSHOT = json.loads((Path(__file__).with_name("schema_keys.json")).read_text())


def test_every_scenario_key_is_kept_with_its_types():
    now = {k: sorted(t.__name__ for t in v[0]) for k, v in SCHEMA.items()}
    missing = sorted(set(SNAPSHOT["keys"]) - set(now))
    assert missing == []
    changed = {k: (SNAPSHOT["keys"][k], now[k]) for k in SNAPSHOT["keys"]
               if now[k] != SNAPSHOT["keys"][k]}
    assert changed == {}


def test_defaults_are_kept():
    for key, value in SNAPSHOT["defaults"].items():
        assert DEFAULTS.get(key) == value, key
