"""LeRobot dataset helpers: write, read, cards, and the in-memory Transitions type."""
