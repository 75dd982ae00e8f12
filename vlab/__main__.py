"""``python -m vlab``: the ``vlab`` command (the program's entry point, above every layer)."""

from vlab.cli import main

raise SystemExit(main())
