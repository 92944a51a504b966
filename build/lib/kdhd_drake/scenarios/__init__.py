"""The shipped scenarios (YAML), installed as the package ``kdhd_drake.scenarios`` (see pyproject.toml)."""
