"""The thesis systems, one folder each: schema, wiring, agents, result, metrics, plots, study.

Each folder's `__init__` exports one `SYSTEM` (`mascot.specs.system.System`);
`mascot.run.registry.SYSTEMS` lists them.
"""
