"""Shared fixtures for the Python tests: where the repository, the `dlpm` CLI and the FMUs are.

`cargo xtask test` builds everything first and passes the locations through the environment:
DLPM_BIN (the `dlpm` executable), DLPM_DIST (the folder with the .fmu files). The package
`dlpm_cosim` comes from the editable install of python/ that xtask makes in .venv.
"""
import json
import os
import pathlib
import subprocess

import pytest

REPO = pathlib.Path(__file__).resolve().parent.parent

# scope="package": tests/ has no __init__.py, so no Package node encloses the tests and pytest
# scopes a package fixture of this top-level conftest to the whole run (one value per run, and
# per worker under pytest-xdist).


@pytest.fixture(scope="package")
def repo_root() -> pathlib.Path:
    return REPO


@pytest.fixture(scope="package")
def dlpm_bin() -> pathlib.Path:
    path = pathlib.Path(os.environ.get("DLPM_BIN", REPO / "target" / "debug" / "dlpm"))
    if not path.exists():
        pytest.fail(f"dlpm executable not found at {path}; run `cargo build -p dlpm` or `cargo xtask test`")
    return path


@pytest.fixture(scope="package")
def dist_dir() -> pathlib.Path:
    return pathlib.Path(os.environ.get("DLPM_DIST", REPO / "dist"))


@pytest.fixture(scope="package")
def dlpm_json(dlpm_bin):
    """Run `dlpm ARGS... --json` and return the parsed output."""

    def run(*args: str):
        out = subprocess.run([str(dlpm_bin), *args, "--json"], check=True, capture_output=True, text=True)
        return json.loads(out.stdout)

    return run

