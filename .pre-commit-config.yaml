# pre-commit install   (once per clone; then these run on the files of every commit)
# pre-commit run --all-files
# ruff's rev is of the minor series pinned in pyproject.toml's test extra (tests/test_packaging.py
# checks it): ruff changes its style in minor releases only, so the hook and `make lint` agree;
# mypy runs in `make lint`.
repos:
  - repo: https://github.com/astral-sh/ruff-pre-commit
    rev: v0.17.8
    hooks:
      - id: ruff-check
      - id: ruff-format
  - repo: https://github.com/pre-commit/pre-commit-hooks
    rev: v6.0.0
    hooks:
      # a shipped policy is ~0.3 MB; training logs and resume states belong in runs/ (ignored)
      - id: check-added-large-files
        args: ["--maxkb=2000"]
