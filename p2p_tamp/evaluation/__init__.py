"""Evaluation: episodes, metrics, experiment suites and pictures of what the model sees."""
