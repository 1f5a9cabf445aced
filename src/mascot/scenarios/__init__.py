"""TOML scenario files: schemas, loading with overrides, registry, wiring."""
