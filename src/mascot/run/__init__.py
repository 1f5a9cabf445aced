"""The run machinery, between the systems and the CLI: what mascot can run (`registry`:
the systems, their scenario models, runners and studies; `scenarios`: a file's kind picks its
model), one run into an output folder (`pipeline`, `folders`), and many runs (`engine`: plan ->
run on an injected executor, local processes or a Dask cluster (`executors`) -> aggregate
(`aggregate`), with resume and failure records), on which `reproduce`, `sweep`, `compare` and
`tuning` are built.

Library code: nothing here prints; progress goes to callbacks, and `mascot.apps.cli` presents.
"""
