"""`python -m mascot`: the command-line interface (how `mascot launch` starts its agents)."""

from mascot.apps.cli import main

main()
