# pre-commit hooks: `pre-commit install` once, then ruff and mypy run before every commit.
# They use the tools of the project's virtual environment (./run.sh test creates it), so
# the versions are those pyproject.toml pins and nothing is downloaded.
repos:
  - repo: local
    hooks:
      - id: ruff
        name: ruff
        entry: .venv/bin/ruff check
        language: system
        types: [python]
        files: ^(src|tests|bench)/
      - id: mypy
        name: mypy
        entry: .venv/bin/mypy
        language: system
        types: [python]
        files: ^src/
        pass_filenames: false
