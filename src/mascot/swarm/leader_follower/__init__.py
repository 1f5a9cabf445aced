"""The leader-follower NMPC swarm that ch. 4 (a predefined path) and ch. 5 (the online
coverage planner) share: its scenario sections, agents, wiring, result and metrics. The two
systems differ only in where the leader's reference comes from (`LeaderReference`) and when
the mission ends."""
