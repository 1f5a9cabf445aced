"""Output folders mascot may write, and how they are replaced without losing anything.

Every folder mascot writes carries a marker file, `.mascot-run` (JSON: mascot version, what
the folder holds, the scenario's hash and the list of files written). An existing folder is
replaced only when it is empty or a mascot folder whose contents are all listed in its
marker; anything else is refused (a user's file is never deleted), unless the user passes
`--overwrite`. Even then the current directory, its parents, the home directory and `/` are
refused. A replacement is staged in a hidden sibling and renamed into place, so a failed or
interrupted run leaves the old folder as it was and no staging folder behind.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from mascot.errors import ConfigError

__all__ = ["MARKER", "check_output_folder", "is_mascot_folder", "staged_folder", "write_marker"]

MARKER = ".mascot-run"


def _files(folder: Path) -> set[str]:
    """Every file and folder below `folder`, as POSIX paths relative to it."""
    return {p.relative_to(folder).as_posix() for p in folder.rglob("*")}


def _marker(folder: Path) -> dict | None:
    try:
        data = json.loads((folder / MARKER).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) and "mascot_version" in data else None


def is_mascot_folder(folder: Path, kind: str | None = None) -> bool:
    """Whether `folder` carries a mascot marker (of `kind`, if given)."""
    data = _marker(folder)
    return data is not None and (kind is None or data.get("kind") == kind)


def write_marker(folder: Path, kind: str, **info: object) -> None:
    """Mark `folder` as written by mascot; list everything in it (so a later replacement can
    tell whether anything was added by someone else). Call it last."""
    from mascot import __version__

    listed = sorted(_files(folder) - {MARKER})
    data = {"mascot_version": __version__, "kind": kind, **info, "files": listed}
    (folder / MARKER).write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")


def _protected(path: Path) -> str | None:
    """Why `path` may never be replaced, or None."""
    here = Path.cwd().resolve()
    if path == Path(path.anchor):
        return "is the root directory"
    if path == here or path in here.parents:
        return "is the current directory or one of its parents"
    if path == Path.home().resolve():
        return "is the home directory"
    return None


def _foreign(folder: Path) -> list[str]:
    """What in an existing folder mascot did not write (empty: the folder may be replaced)."""
    present = _files(folder)
    if not present:
        return []
    data = _marker(folder)
    if data is None:
        return sorted(present)
    listed = set(data.get("files", [])) | {MARKER}
    return sorted(present - listed)


def check_output_folder(out_dir: Path, *, overwrite: bool = False, option: str = "--out") -> None:
    """Refuse, before any work, an output folder mascot could not or may not write.

    Raises ConfigError naming `option` when the path is a file or lies under one, cannot be
    written, is protected, or holds anything mascot did not write (unless `overwrite`).
    """
    shown = str(out_dir)
    path = out_dir.resolve()
    why = _protected(path)
    if why:
        raise ConfigError(f"{option} {shown}: {why}; mascot never replaces it (choose a subfolder)")
    if path.exists() and not path.is_dir():
        raise ConfigError(f"{option} {shown}: is a file, not a folder")
    existing = path
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir():
        raise ConfigError(f"{option} {shown}: lies under {str(existing)!r}, which is a file")
    if existing == path:
        foreign = _foreign(path)
        if foreign and not overwrite:
            raise ConfigError(
                f"{option} {shown}: the folder holds files mascot did not write "
                f"({', '.join(foreign[:3])}{', ...' if len(foreign) > 3 else ''}); "
                "choose another folder, or pass --overwrite to replace it"
            )
        existing = path.parent
    try:  # the staging folder will be created next to the output folder
        Path(tempfile.mkdtemp(prefix=".mascot-probe.", dir=existing)).rmdir()
    except OSError as err:
        raise ConfigError(
            f"{option} {shown}: cannot write in {str(existing)!r} ({err.strerror})"
        ) from None


@contextmanager
def staged_folder(
    out_dir: Path, *, kind: str, overwrite: bool = False, **info: object
) -> Iterator[Path]:
    """A hidden sibling of `out_dir` to write into, marked and renamed to `out_dir` when the
    block ends normally (replacing what `check_output_folder` allows) and deleted when it
    raises or is interrupted: nothing is ever half-written."""
    check_output_folder(out_dir, overwrite=overwrite)
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.", dir=out_dir.parent))
    umask = os.umask(0)
    os.umask(umask)
    tmp.chmod(0o777 & ~umask)  # mkdtemp makes it private; the result folder should not be
    old = None  # where the folder being replaced waits until the new one is in place
    try:
        yield tmp
        write_marker(tmp, kind, **info)
        check_output_folder(out_dir, overwrite=overwrite)  # nothing appeared meanwhile
        if out_dir.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.old.", dir=out_dir.parent))
            os.replace(out_dir, old / "previous")
        os.replace(tmp, out_dir)
    except BaseException:
        if old is not None and not out_dir.exists():
            os.replace(old / "previous", out_dir)  # interrupted between the two renames
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    finally:
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
