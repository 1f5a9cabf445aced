"""Closed loops and their result containers."""
