"""What figures and animations are written as: shared by :mod:`crowdbench.render` and its CLI."""

DISC_INTERVAL = 4.0  # s: default time between the instants whose discs a figure draws
STATIC_SUFFIXES = (".png", ".pdf", ".svg")
ANIMATION_SUFFIXES = (".gif", ".mp4")
