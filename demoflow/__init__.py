"""demoflow: a dataset-centric pipeline for learning from a few demonstrations."""

__version__ = "0.1.0"
