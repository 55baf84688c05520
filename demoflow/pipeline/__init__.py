"""demoflow.pipeline."""
