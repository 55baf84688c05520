"""demoflow.rewards."""
