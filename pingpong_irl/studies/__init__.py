"""The study layer: questions answered with the estimators (the demo; horizon comparison, skill classification)."""
