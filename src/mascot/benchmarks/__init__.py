"""Performance targets measured by `mascot bench`: one module per chapter, `bench_*.py`."""
