"""mascot: Multi-Agent Systems COntrol Toolkit.

Distributed control of camera-drone swarms and islanded DC microgrids, built from the thesis
"Distributed Control of Multi-Agent Systems: Formation Strategies and Consensus in Networked
Applications". The command-line interface is `mascot` (see `mascot --help`).
"""

from mascot.errors import ConfigError, SolverFallbackWarning

__all__ = ["ConfigError", "SolverFallbackWarning", "__version__"]

__version__ = "0.1.0"
