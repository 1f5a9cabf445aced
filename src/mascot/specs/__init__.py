"""Pure-data specs: what a system is (`system`), what a study runs (`study`, `plan`).

They sit low in the layers so that a system folder can declare its own `System` and its
studies without importing the machinery that runs them (`mascot.run`).
"""
