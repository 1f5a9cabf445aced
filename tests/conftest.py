"""The test processes run mascot as its command does: `mascot.apps` limits BLAS to one thread
before NumPy loads, and a run in a test process must compute what `mascot run` and the agent
processes of `mascot launch` compute (more threads change the last bits of some products)."""

import mascot.apps  # noqa: F401
