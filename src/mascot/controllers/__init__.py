"""Controllers: the NMPC solver interface and the coverage NMPC of ch. 4."""
