"""Exceptions raised by mascot.

`ConfigError` is the only error a user should normally see: the CLI prints its one-line message
and exits with code 2, without a traceback.
"""

from __future__ import annotations

__all__ = ["ConfigError", "SolverFallbackWarning"]


class ConfigError(ValueError):
    """Invalid user input: a scenario key, a CLI argument or a missing file.

    The message is one line that names the key (dotted path) and says what is allowed.
    """


class SolverFallbackWarning(RuntimeWarning):
    """An NMPC solve failed and the controller fell back to its shifted previous plan."""
