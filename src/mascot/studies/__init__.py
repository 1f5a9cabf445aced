"""The Monte Carlo engine: plan (run specs with child seeds) -> run (an injected executor:
local processes or a Dask cluster) -> aggregate, with resume, failure records and progress.

`plan` says what to run as plain data, `engine` runs a plan into a study folder, `executors`
opens the local process pool or a Dask cluster, `aggregate` reduces the runs' metrics per
sweep point. `mascot sweep` and `mascot reproduce` are both built on it.
"""
