"""demoflow.rl."""
