"""demoflow.eval."""
