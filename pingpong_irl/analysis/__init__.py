"""Studies built on the estimators: horizon comparison, skill classification, reports, the demo."""
