"""demoflow.envs."""
