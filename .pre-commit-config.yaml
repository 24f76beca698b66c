# `pre-commit install` runs the linter before every commit; `.ci/run` runs the same check.
repos:
  - repo: https://github.com/astral-sh/ruff-pre-commit
    rev: v0.17.8  # the ruff version the configuration in pyproject.toml was checked with
    hooks:
      - id: ruff
