"""Generated documentation is current, and the README's commands are the CI's."""

from __future__ import annotations

import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_parameter_table_is_current():
    spec = importlib.util.spec_from_file_location("mpt", ROOT / "scripts" / "make_param_table.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    assert (ROOT / "docs" / "parameters.md").read_text() == mod.render(), \
        "docs/parameters.md is stale: run python scripts/make_param_table.py"
    assert (ROOT / "docs" / "env_config.md").read_text() == mod.render_env(), \
        "docs/env_config.md is stale: run python scripts/make_param_table.py"


def test_ci_runs_the_readme_test_command():
    readme = (ROOT / "README.md").read_text()
    ci = (ROOT / ".ci" / "run").read_text()
    cmd = 'python -m pip install -e ".[dev]" && python -m pytest -q'
    assert cmd in readme and cmd in ci
    assert "ruff check" in ci
