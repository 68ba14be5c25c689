"""`dlpm coupling --build-tables [DIR]`: loads or builds the default coupling tables.

The "loaded" test uses the cache directory `cargo xtask test` fills before the tests, the one
default of the CLI, the FMUs and xtask (`DLPM_CACHE_DIR`, else `$XDG_CACHE_HOME/dlpm`, else
~/.cache/dlpm). Run alone on a clean machine it first builds the tables there (1-2.5 min on the
2-core machine), then checks that the second call loads them.
"""
import json
import os
import pathlib
import re
import subprocess
import time


def test_build_tables_into_a_file_path_fails_at_once_naming_the_directory(dlpm_bin, tmp_path):
    not_a_dir = tmp_path / "plain-file"
    not_a_dir.write_text("x")
    t0 = time.monotonic()
    r = subprocess.run(
        [str(dlpm_bin), "coupling", "--build-tables", str(not_a_dir), "--json"],
        capture_output=True,
        text=True,
    )
    assert r.returncode != 0
    assert "coupling cache dir" in r.stderr and str(not_a_dir) in r.stderr, r.stderr
    # it must not spend the minutes of stage 1 before finding out
    assert time.monotonic() - t0 < 20


def default_cache_dir():
    """The rule of `dlpm::em::actuation::cache_dir`, which every part follows."""
    for var, tail in (("DLPM_CACHE_DIR", ()), ("XDG_CACHE_HOME", ("dlpm",)), ("HOME", (".cache", "dlpm"))):
        if os.environ.get(var):
            return pathlib.Path(os.environ[var], *tail)
    raise AssertionError("no DLPM_CACHE_DIR, XDG_CACHE_HOME or HOME")


def test_without_a_directory_the_tables_go_to_the_one_default_cache(dlpm_bin):
    r = subprocess.run([str(dlpm_bin), "coupling", "--build-tables", "--json"], capture_output=True, text=True,
                       timeout=600)
    assert r.returncode == 0, r.stderr
    assert pathlib.Path(json.loads(r.stdout)["path"]).parent == default_cache_dir()


def test_existing_tables_are_loaded_fast_and_the_json_names_file_key_and_size(dlpm_bin):
    cache = default_cache_dir()
    # loads (or, on a clean machine, builds) the default tables; the call under test must then load
    subprocess.run([str(dlpm_bin), "coupling", "--build-tables", str(cache)], capture_output=True, check=True, timeout=600)
    r = subprocess.run(
        [str(dlpm_bin), "coupling", "--build-tables", str(cache), "--json"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["status"] == "loaded", out
    assert re.fullmatch(r"[0-9a-f]{16}", out["key"]), out
    path = pathlib.Path(out["path"])
    assert path.name == f"coupling-{out['key']}.bin"
    assert path.stat().st_size == out["bytes"]
    # 2 layers x 171 x 171 x 9 nodes x 16 f32: the full default grid, not a sub-range
    assert out["bytes"] > 2 * 171 * 171 * 9 * 16 * 4
    assert out["build_s"] < 10
    # the text form prints the same path and key
    t = subprocess.run(
        [str(dlpm_bin), "coupling", "--build-tables", str(cache)], capture_output=True, text=True, check=True
    )
    assert str(path) in t.stdout and out["key"] in t.stdout
