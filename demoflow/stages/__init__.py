"""demoflow.stages."""
