"""The scenario files shipped with mascot (`mascot list`), what a command-line scenario
argument names (a path, or the name of a shipped file), and how a user's file is read."""

from __future__ import annotations

import errno
import os
import stat
from importlib import resources
from pathlib import Path

from mascot.errors import ConfigError

__all__ = ["EXPERIMENTS_DIR", "find_scenario", "named_scenarios", "read_text_file"]

# The shipped scenario files are package data (`experiments/` at the repository root links here),
# so they are found the same way from an editable and from a normal install.
EXPERIMENTS_DIR = Path(str(resources.files("mascot") / "experiments"))


def named_scenarios(directory: Path = EXPERIMENTS_DIR) -> dict[str, Path]:
    """Scenario files shipped in experiments/, by name (file stem)."""
    return {p.stem: p for p in sorted(directory.glob("*.toml"))}


def find_scenario(name_or_path: str | Path) -> Path:
    """The file a command-line scenario argument means: an existing path, else the shipped
    scenario of that name (`mascot list`); a path that does not exist is returned as given
    (reading it reports it missing)."""
    path = Path(name_or_path)
    if os.path.lexists(path):
        return path
    shipped = named_scenarios()
    if path.suffix == ".toml" or len(path.parts) > 1:
        if path.stem in shipped:  # e.g. experiments/ch4_sine_n5.toml outside the repository
            raise ConfigError(
                f"scenario file {str(path)!r}: not found; mascot ships a scenario of that "
                f"name: `{path.stem}` (`mascot list` shows them)"
            )
        return path
    if str(name_or_path) in shipped:
        return shipped[str(name_or_path)]
    raise ConfigError(
        f"scenario {str(name_or_path)!r}: no such file and no shipped scenario of that name "
        f"(`mascot list` shows them)"
    )


def read_text_file(path: Path, what: str, *, max_bytes: int) -> str:
    """The UTF-8 text of a user's file, or a one-line ConfigError that says what the path is
    instead: missing, a broken link or a link loop, a directory, a FIFO, device or socket (not
    opened: reading one can block for ever), unreadable, larger than `max_bytes` (the budget of
    what is parsed into memory) or not UTF-8. `what` names the file in the message."""
    name = f"{what} {str(path)!r}"
    try:
        mode = os.stat(path)
    except FileNotFoundError:
        if os.path.islink(path):
            raise ConfigError(
                f"{name}: a symbolic link to {os.readlink(path)!r}, which does not exist"
            ) from None
        raise ConfigError(f"{name}: not found") from None
    except OSError as err:
        if err.errno == errno.ELOOP:
            raise ConfigError(f"{name}: a symbolic link loop (it never reaches a file)") from None
        raise ConfigError(f"{name}: cannot be read ({err.strerror})") from None
    kind = _not_regular(mode.st_mode)
    if kind:
        raise ConfigError(f"{name}: is {kind}, not a regular file")
    if mode.st_size > max_bytes:
        raise ConfigError(
            f"{name}: {mode.st_size / 2**20:.1f} MiB, more than the {max_bytes / 2**20:g} MiB "
            "mascot reads from such a file"
        )
    try:
        data = path.read_bytes()
    except OSError as err:
        raise ConfigError(f"{name}: cannot be read ({err.strerror})") from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as err:
        raise ConfigError(f"{name}: not UTF-8 text (byte {err.start})") from None


def _not_regular(mode: int) -> str:
    """What a file that is not a regular file is ('' for a regular file)."""
    if stat.S_ISREG(mode):
        return ""
    if stat.S_ISDIR(mode):
        return "a directory"
    if stat.S_ISFIFO(mode):
        return "a FIFO (named pipe)"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a file"
