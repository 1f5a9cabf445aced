"""mascot: Multi-Agent Systems COntrol Toolkit.

Distributed control of camera-drone swarms and islanded DC microgrids, built from the thesis
"Distributed Control of Multi-Agent Systems: Formation Strategies and Consensus in Networked
Applications". The command-line interface is `mascot` (see `mascot --help`).
"""

import os as _os

# crazyflow (the optional plant, `runtime.crazyflow`) needs SciPy's array-API mode, which can
# only be chosen before SciPy is first imported: mascot chooses it for every run, so a run
# computes the same whichever plant it flies on (SciPy on NumPy arrays is unchanged by it).
_os.environ.setdefault("SCIPY_ARRAY_API", "1")

from mascot.errors import ConfigError, SolverFallbackWarning  # noqa: E402

__all__ = ["ConfigError", "SolverFallbackWarning", "__version__"]

__version__ = "0.1.0"
