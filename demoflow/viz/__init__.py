"""demoflow.viz."""
