"""Graphs, consensus and formation laws (later: triggers and transports)."""
