"""demoflow.experts."""
