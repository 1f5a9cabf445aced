"""Pure dynamics f(x, u, *, params) with CasADi twins, and the camera footprint."""
