"""The command line and the library calls behind it (run, reproduce, bench)."""

import os

# The controllers' matrices are small (tens of rows), so BLAS threads cost more than they save,
# and with --jobs processes they oversubscribe the cores: a ch. 6 run (N = 8) took 19.4 s of CPU
# for 12.6 s wall with OpenBLAS' threads, 10.9 s for 11.3 s on one. Set before numpy loads (this
# package is imported first by the `mascot` command and inherited by its worker processes); a
# value the user set wins.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")
