"""python/compare_tables.py: the largest relative difference per group of two tables.json."""
import copy
import json
import subprocess
import sys


def tables():
    row = {"exp1_nm": 0.14, "exp2_nm": 3854.2, "exp3_nm": 61.49, "reduction_pct": 98.41,
           "identified_frequency_hz": 222.1}
    t = {"standstill": {"mode1": dict(row)}, "motion": {"mode1": dict(row)},
         "rigid_body_baseline": {"standstill": {"mode1": {"rigid_body_nm": 0.142}},
                                 "motion": {"mode1": {"rigid_body_nm": 26.7}}},
         "tracking": {"standstill_mode1_exp2": {"rms_qhat_minus_r": [6.7e-9, 9.6e-9, 1.07e-7, 0, 0, 0]}}}
    return t


def test_it_names_the_largest_difference_of_each_group(tmp_path, repo_root):
    a, b = tables(), tables()
    b = copy.deepcopy(b)
    b["motion"]["mode1"]["exp3_nm"] = 61.49 * (1 + 2e-4)
    b["standstill"]["mode1"]["exp2_nm"] = 3854.2 * (1 - 1e-5)
    b["tracking"]["standstill_mode1_exp2"]["rms_qhat_minus_r"][1] = 9.6e-9 * 1.02
    for name, t in (("a", a), ("b", b)):
        (tmp_path / f"{name}.json").write_text(json.dumps(t))
    out = subprocess.run([sys.executable, str(repo_root / "python" / "compare_tables.py"), str(tmp_path / "a.json"),
                          str(tmp_path / "b.json")], capture_output=True, text=True, check=True).stdout
    assert "Tables II and III: largest relative difference 0.0002 (motion mode1 exp3_nm: 61.49 -> 61.5023)" in out
    assert "rigid-body baselines: largest relative difference 0 " in out
    assert "RMS tracking q̂ - r: largest relative difference 0.02 (standstill_mode1_exp2 y" in out
