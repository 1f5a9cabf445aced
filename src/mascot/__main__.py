"""`python -m mascot`: the command-line interface (how `mascot launch` starts its agents)."""

from mascot.apps.cli import main

if __name__ == "__main__":
    main()
