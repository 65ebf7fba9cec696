# pre-commit install  (then every commit runs these; `pre-commit run --all-files` runs them on demand)
repos:
  - repo: local  # the tools of the dev extra, so no hook repository is fetched
    hooks:
      - id: ruff
        name: ruff check
        entry: ruff check --fix
        language: system
        types: [python]
      - id: ruff-format
        name: ruff format
        entry: ruff format
        language: system
        types: [python]
      - id: mypy
        name: mypy (package, settings in pyproject.toml)
        entry: mypy
        language: system
        types: [python]
        pass_filenames: false
