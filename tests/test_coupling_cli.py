"""`dlpm coupling --build-tables DIR` (issue 5): loads or builds the default coupling tables.

Building from scratch takes 1.5-2.5 min on the 2-core machine (over this file's budget), so the
"loaded" test uses the tables that `dlpm coupling --build-tables target/coupling-cache` (or
the coupling bench) left in the repository's target/ and is skipped, saying so, when absent.
"""
import json
import pathlib
import re
import subprocess
import time

import pytest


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


def test_existing_tables_are_loaded_fast_and_the_json_names_file_key_and_size(dlpm_bin, repo_root):
    cache = repo_root / "target" / "coupling-cache"
    if not any(cache.glob("coupling-[0-9a-f]*.bin")):
        pytest.skip(f"no default tables in {cache}: run `dlpm coupling --build-tables {cache}` (~2 min)")
    r = subprocess.run(
        [str(dlpm_bin), "coupling", "--build-tables", str(cache), "--json"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    if out["status"] != "loaded":
        pytest.skip("the cached tables were for another configuration; they were rebuilt now")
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
