"""debrismps: 3-D explicit MPS for debris flows."""
__version__ = "0.1.0"
