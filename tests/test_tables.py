"""The tables beside the paper's that the README and docs/results.md show are the committed
reproductions in docs/tables/ (`reproduce --realism calibrated|typical|nominal`, their
`tables.json`), rendered by `experiments.markdown_table`; and the calibrated one's Table II is
what the FMUs of this build give today with the shipped calibration (the function `calibrate`
fits with, so this is also its smoke). A change of the physics that moves Table II fails here
until the calibration and the tables are redone; a table edited by hand fails at once."""
import json
import math
import pathlib
import re
import subprocess
import sys

import pytest

from dlpm_cosim import calibrate, experiments

REPO = pathlib.Path(__file__).resolve().parent.parent
TABLES = REPO / "docs" / "tables"


def committed(name):
    return json.loads((TABLES / f"{name}.json").read_text())


def block(text, name="tables"):
    m = re.search(rf"<!-- {name} -->\n(.*?)\n<!-- /{name} -->", text, re.S)
    assert m, f"no <!-- {name} --> ... <!-- /{name} --> block"
    return m.group(1).strip()


def test_readme_and_results_show_the_committed_reproductions():
    calibrated = experiments.markdown_table(committed("calibrated"))
    assert block((REPO / "README.md").read_text()) == calibrated
    results = (REPO / "docs" / "results.md").read_text()
    for name in ("calibrated", "typical", "nominal"):
        assert block(results, f"tables-{name}") == experiments.markdown_table(committed(name)), name


def test_committed_reproductions_record_their_realism_and_drive():
    for name in ("calibrated", "typical", "nominal"):
        s = committed(name)["settings"]
        assert s["realism"] == name and s["drive"] == "model", s
    assert committed("calibrated")["settings"]["calibration"].endswith("calibration.json")


def test_shipped_calibration_fits_table_ii_only_within_its_ranges():
    c = json.loads(calibrate.SHIPPED.read_text())
    assert set(c["targets"]["e_l2_nm"]) == {f"mode{m}_exp{k}" for m in (1, 2) for k in (1, 2, 3)}
    assert "Table II" in c["targets"]["source"] and len(c["fitted"]) <= 4
    for name, v in c["fitted"].items():
        lo, hi = c["parameters"][name]["range"]
        assert lo <= v <= hi, (name, v)
    assert c["plant_config"] == calibrate.plant_config(c["fitted"])


def test_table_ii_of_this_build_is_the_committed_calibrated_one(dist_dir, dlpm_bin, tmp_path):
    c = json.loads(calibrate.SHIPPED.read_text())
    e = calibrate.table2(c["fitted"], dist_dir, dlpm_bin, tmp_path, workers=2,
                         settle_s=c["settings"]["settle_s"], capture_s=c["settings"]["capture_s"])
    t = committed("calibrated")["standstill"]
    for (m, k), v in e.items():
        ref = t[f"mode{m}"][f"{k}_nm"]
        print(f"mode {m} {k}: {v:.6g} nm (committed {ref:.6g})")
        assert math.isclose(v, ref, rel_tol=1e-9), (m, k, v, ref)


def test_calibrate_cli_evaluates_and_names_its_targets(dist_dir, dlpm_bin, tmp_path):
    """`calibrate --eval` on short runs: it prints the targets (Table II only) and a trial."""
    out = subprocess.run([sys.executable, "-m", "dlpm_cosim.calibrate", "--eval", "--dist", str(dist_dir),
                          "--dlpm", str(dlpm_bin), "--out", str(tmp_path), "--settle", "0.6", "--capture", "0.3"],
                         capture_output=True, text=True, timeout=600)
    print(out.stdout, out.stderr)
    assert out.returncode == 0
    assert "targets (Table II only" in out.stdout and "trial 1:" in out.stdout
    assert len(json.loads((tmp_path / "trials.json").read_text())) == 1
    bad = subprocess.run([sys.executable, "-m", "dlpm_cosim.calibrate", "--eval", "--start", "modulus=1",
                          "--dist", str(dist_dir), "--dlpm", str(dlpm_bin), "--out", str(tmp_path)],
                         capture_output=True, text=True)
    assert bad.returncode == 2 and "--start modulus=1" in bad.stderr


@pytest.mark.parametrize("name", ["calibrated", "typical", "nominal"])
def test_realism_names_give_the_plant_parameters(name, tmp_path):
    from dlpm_cosim import reproduce
    realism, calibration = reproduce.realism_of(name, out=tmp_path)
    params = experiments.plant_realism(realism)
    if name == "nominal":
        assert params == {"realism": False} and calibration is None
    elif name == "typical":
        assert params == {"realism": True} and calibration is None
    else:
        assert params["realism"] is True and pathlib.Path(calibration) == calibrate.SHIPPED
        assert json.loads(pathlib.Path(params["config"]).read_text()) == \
            json.loads(calibrate.SHIPPED.read_text())["plant_config"]


def test_table_iii_of_this_build_is_the_committed_calibrated_one(dist_dir, dlpm_bin, tmp_path):
    """Table III is predicted, not fitted: the motion runs (with the learned feedforward, as
    `reproduce`) of this build with the shipped calibration give the committed figures."""
    from dlpm_cosim import reproduce
    realism, _ = reproduce.realism_of("calibrated", out=tmp_path)
    s = committed("calibrated")["settings"]
    _, results = experiments.run_all(dist_dir, dlpm_bin, tmp_path, realism=realism, settle_s=s["settle_s"],
                                     capture_s=s["capture_s"], workers=2, kinds=("motion",), modes=(1, 2),
                                     exps=("exp1", "exp2", "exp3"), learn_trials=s["learn_trials"], traces=False,
                                     identify=False, progress=lambda line: None)
    t = committed("calibrated")["motion"]
    for m in (1, 2):
        for k in ("exp1", "exp2", "exp3"):
            r = results[f"motion_mode{m}_{k}"]
            assert r["error"] is None, r["error"]
            ref = t[f"mode{m}"][f"{k}_nm"]
            print(f"motion mode {m} {k}: {r['e_l2_nm']:.6g} nm (committed {ref:.6g})")
            assert math.isclose(r["e_l2_nm"], ref, rel_tol=1e-9), (m, k, r["e_l2_nm"], ref)


def test_the_calibrated_plates_modes_are_those_the_docs_quote(dlpm_json, tmp_path):
    """README and results.md §2: the calibrated plate (with the realism's 20 g corner mass) has its
    twist mode at 128 Hz and mode 2 at 504.0 Hz (`dlpm modes --config`). The calibration's plate
    keys (modulus, shear, bond gradient) are plate spec keys of the same names."""
    realism = json.loads(calibrate.SHIPPED.read_text())["plant_config"]["realism"]
    cfg = tmp_path / "plate.json"
    cfg.write_text(json.dumps(dict(realism, corner_mass_kg=0.02)))
    f = [m["frequency_hz"] for m in dlpm_json("modes", "--config", str(cfg))["modes"]]
    print(f)
    assert (round(f[0], 1), round(f[1], 1), round(f[3]), round(f[4])) == (128.4, 504.0, 757, 834)
