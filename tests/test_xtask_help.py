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


def test_reproduce_help_of_xtask_lists_exactly_the_modules_options():
    xtask = os.environ.get("DLPM_XTASK")
    if not xtask:
        pytest.fail("DLPM_XTASK not set: run through `cargo xtask test`")
    mine = subprocess.run([xtask, "reproduce", "--help"], capture_output=True, text=True, check=True).stdout
    script = subprocess.run([sys.executable, "-m", "dlpm_cosim.reproduce", "--help"],
                            capture_output=True, text=True, check=True).stdout
    theirs = options(script) - {"--help"}
    print(sorted(options(mine)), sorted(theirs))
    assert options(mine) == theirs


def test_sweep_help_of_xtask_lists_exactly_the_modules_options():
    """Likewise `cargo xtask sweep` and `python -m dlpm_cosim.sweep` (less --dist and --dlpm,
    which xtask gives itself and the module's --help does not show)."""
    xtask = os.environ.get("DLPM_XTASK")
    if not xtask:
        pytest.fail("DLPM_XTASK not set: run through `cargo xtask test`")
    mine = subprocess.run([xtask, "sweep", "--help"], capture_output=True, text=True, check=True).stdout
    module = subprocess.run([sys.executable, "-m", "dlpm_cosim.sweep", "--help"],
                            capture_output=True, text=True, check=True).stdout
    assert options(mine) == options(module) - {"--help"}


def test_calibrate_help_of_xtask_lists_exactly_the_modules_options():
    """Likewise `cargo xtask calibrate` and `python -m dlpm_cosim.calibrate` (less the hidden --dist
    and --dlpm)."""
    xtask = os.environ.get("DLPM_XTASK")
    if not xtask:
        pytest.fail("DLPM_XTASK not set: run through `cargo xtask test`")
    mine = subprocess.run([xtask, "calibrate", "--help"], capture_output=True, text=True, check=True).stdout
    module = subprocess.run([sys.executable, "-m", "dlpm_cosim.calibrate", "--help"],
                            capture_output=True, text=True, check=True).stdout
    assert options(mine) == options(module) - {"--help"}
