"""Robot models (SDFormat), installed as the package ``kdhd_drake.models`` (see pyproject.toml)."""
