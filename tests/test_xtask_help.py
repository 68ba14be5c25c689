"""`cargo xtask reproduce` checks its options itself, before building, and then hands them to
`python -m dlpm_cosim.reproduce`: the two lists must be the same, or an option would pass xtask's check
and fail in the script after the build (or the script's option would be refused by xtask).
DLPM_XTASK is the xtask binary (`cargo xtask test` sets it)."""
import os
import pathlib
import re
import subprocess
import sys

import pytest

REPO = pathlib.Path(__file__).resolve().parent.parent


def options(text):
    return set(re.findall(r"(?m)^\s+(--[a-z][a-z-]*)", text))


@pytest.mark.parametrize("command", ["reproduce", "sweep", "calibrate"])
def test_help_of_xtask_lists_exactly_the_modules_options(command):
    """`cargo xtask COMMAND --help` and `python -m dlpm_cosim.COMMAND --help` name the same options
    (less the module's hidden --dist and --dlpm, which xtask gives itself)."""
    xtask = os.environ.get("DLPM_XTASK")
    if not xtask:
        pytest.fail("DLPM_XTASK not set: run through `cargo xtask test`")
    mine = subprocess.run([xtask, command, "--help"], capture_output=True, text=True, check=True).stdout
    module = subprocess.run([sys.executable, "-m", f"dlpm_cosim.{command}", "--help"],
                            capture_output=True, text=True, check=True).stdout
    print(sorted(options(mine)), sorted(options(module)))
    assert options(mine) == options(module) - {"--help"}
