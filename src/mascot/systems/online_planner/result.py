"""Result container of a ch. 5 mission (saved as `trace.npz` by `runtime.trace.NpzTrace`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mascot.systems.path_nmpc.result import SwarmResult

__all__ = ["CoverageResult"]


@dataclass(frozen=True)
class CoverageResult(SwarmResult):
    """A ch. 5 mission: a `SwarmResult` whose `path_ref` is the planner's reference (the
    planned path, one point per sample) and `path_xy` that path thinned for plots.

    Attributes
    ----------
    planner_p : (T,) percent, the overlap p the planner decided step k on (in a turn the
        overlap with the region beyond the lateral border; Algorithm 1)
    turning : (T,) bool, the planner was in a turning manoeuvre at step k
    """

    planner_p: np.ndarray
    turning: np.ndarray
