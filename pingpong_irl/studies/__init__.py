"""Studies built on the estimators: the demo now; horizon comparison and skill classification join it."""
