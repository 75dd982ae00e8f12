"""Build hook: ship the top-level ``scenarios/`` and ``mjcf/`` folders inside the package.

The repository keeps the scenario files and the MJCF snapshots at the top
level (where a user of a checkout edits and reads them); a wheel carries
copies under ``vlab/_bundled/`` so an installed vlab finds them too
(:func:`vlab.scenarios.loader.scenario_dir`).  Everything else is declared
in ``pyproject.toml``.
"""

import shutil
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

ROOT = Path(__file__).resolve().parent
BUNDLED = {"scenarios": "*.toml", "mjcf": "*.xml"}


class BuildWithBundledData(build_py):
    """``build_py`` that also copies ``scenarios/*.toml`` and ``mjcf/*.xml`` into the build."""

    def run(self):
        super().run()
        for folder, pattern in BUNDLED.items():
            target = Path(self.build_lib) / "vlab" / "_bundled" / folder
            target.mkdir(parents=True, exist_ok=True)
            for src in sorted((ROOT / folder).glob(pattern)):
                shutil.copy2(src, target / src.name)


setup(cmdclass={"build_py": BuildWithBundledData})
