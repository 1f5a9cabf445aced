"""The command line and the library calls behind it (run, reproduce, bench)."""
