"""mascot.communication."""
