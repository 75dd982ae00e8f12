"""Output folders: checked before the work, written whole in a hidden sibling, moved into place.

Every command that writes a folder (a run, a margins study, the discrepancy
workflow) goes through here: :func:`check_out_folder` finds an unusable
location *before* anything is computed, and :func:`staged_folder` builds the
folder as ``.NAME.partial-XXXXXXXXXXXX`` beside it and moves it into place
in one ``os.replace``, so a folder named NAME is always complete.
"""

from __future__ import annotations

import os
import shutil
import uuid
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path

from vlab.core.errors import ScenarioError

__all__ = ["check_out_folder", "movable", "staged_folder"]


def _sibling(folder: Path, kind: str) -> Path:
    """A hidden, unique sibling of ``folder``: ``.NAME.<kind>-<12 hex>``."""
    return folder.parent / f".{folder.name}.{kind}-{uuid.uuid4().hex[:12]}"


#: characters the hidden temporary sibling adds to a folder's name
_TEMP_EXTRA = len(_sibling(Path("x"), "partial").name) - len("x")


def _name_max(where: Path) -> int:
    try:
        return os.pathconf(where, "PC_NAME_MAX")
    except (OSError, ValueError):
        return 255


def _probe(where: Path) -> str | None:
    """Why a folder cannot be created in ``where`` (None when it can: tried, then removed)."""
    probe = where / f".vlab-probe-{uuid.uuid4().hex[:12]}"
    try:
        probe.mkdir()
    except OSError as exc:
        return f"cannot write in {where} ({exc.strerror or exc})"
    probe.rmdir()
    return None


def check_out_folder(folder: str | Path, *, force: bool = False, key: str = "--out") -> Path:
    """Check, before a run, that its output folder can be written; returns it as a Path.

    Refuses an empty path, a file, a path under a file, a non-empty folder
    without ``force``, a name too long for the filesystem (with room for
    the temporary sibling) and a place where a folder cannot be created (a
    read-only, immutable or foreign folder: tried with a probe folder that
    is removed at once).  Nothing is left behind.

    Raises
    ------
    ScenarioError
        ``key`` (``--out`` by default) naming the path and the reason.
    """
    if str(folder).strip() == "":
        raise ScenarioError(key, str(folder), "empty path: give a folder name")
    folder = Path(folder)
    longest = max((len(part.encode()) for part in folder.parts), default=0)
    limit = _name_max(Path(folder.anchor or ".")) - _TEMP_EXTRA
    if longest > limit:
        raise ScenarioError(key, str(folder)[:60] + "...",
                            f"a name of {longest} bytes is too long (at most {limit} here)")
    try:
        if folder.exists() and not folder.is_dir():
            raise ScenarioError(key, str(folder), "is a file, not a folder")
        if folder.is_dir() and any(folder.iterdir()) and not force:
            raise ScenarioError(key, str(folder), "not empty (use --force to replace it)")
        ancestor = folder.absolute().parent
        while not ancestor.exists():
            ancestor = ancestor.parent
    except OSError as exc:
        raise ScenarioError(key, str(folder), f"cannot be used ({exc.strerror or exc})") from None
    if not ancestor.is_dir():
        raise ScenarioError(key, str(folder), f"is under {ancestor}, a file, not a folder")
    where = folder if folder.is_dir() and not movable(folder) else ancestor
    problem = _probe(where)
    if problem:
        raise ScenarioError(key, str(folder), problem)
    return folder


def movable(folder: Path) -> bool:
    """Whether ``folder`` can be written whole and moved into place.

    False for a symbolic link and for the working directory or a folder
    holding it (replacing those would not write where the caller looks).
    """
    if folder.is_symlink():
        return False
    if not folder.exists():
        return True
    return not Path.cwd().resolve().is_relative_to(folder.resolve())


@contextmanager
def staged_folder(folder: str | Path, *, force: bool = False,
                  keep: Iterable[str] = ()) -> Iterator[Path]:
    """Build a whole output folder in a hidden sibling, then move it into place.

    ``with staged_folder(out) as tmp:`` yields the temporary folder (on the
    same filesystem); when the block ends normally it replaces ``folder`` in
    one ``os.replace`` (an old non-empty ``folder``, allowed only with
    ``force``, is first renamed aside and removed after), and when it raises
    nothing is left but the old ``folder``.  The sub-folders named in
    ``keep`` are copied from the old folder first (resuming its runs).

    Raises
    ------
    ScenarioError
        ``--out`` for a folder :func:`check_out_folder` refuses (a file, non-empty
        without ``force``, ...).
    """
    folder = check_out_folder(folder, force=force)
    full = folder.is_dir() and any(folder.iterdir())
    folder.parent.mkdir(parents=True, exist_ok=True)
    tmp = _sibling(folder, "partial")
    tmp.mkdir()
    try:
        for name in keep if full else ():
            if (folder / name).is_dir():
                shutil.copytree(folder / name, tmp / name, symlinks=True)
        yield tmp
        old = _sibling(folder, "old")
        if folder.exists():
            os.replace(folder, old)
        os.replace(tmp, folder)
        shutil.rmtree(old, ignore_errors=True)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
