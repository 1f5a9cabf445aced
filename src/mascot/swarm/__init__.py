"""What every swarm shares: the result base, the altitude map, the measurement, the
sensors, the mission (plant, agents, sensors, transport, stop rule, result), the shared
scenario sections and their wiring, and the leader-follower NMPC agents of ch. 4 and ch. 5."""
