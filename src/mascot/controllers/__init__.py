"""mascot.controllers."""
