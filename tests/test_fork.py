"""Forking runs from an FMU state (`master.run(save_state=True)`, `run(start=snapshot)`): the
FMUs' own fmi2GetFMUstate / fmi2SerializeFMUstate / fmi2DeSerializeFMUstate / fmi2SetFMUstate,
and the controller's tunable parameters (commutation, ff_oa, dist_amp, modal_damping) set after
the restore. A fork with the snapshot's parameters continues the uninterrupted run bit for bit;
a tuned parameter acts from the next sample; a fixed one cannot change."""
import gzip
import math
import pickle
import re
import subprocess
import sys

import numpy as np
import pytest

from dlpm_cosim import experiments, master, sweep

PLANT = {"realism": True, "y0": -0.02}
CTRL = {"y_ref": -0.02, "dist_freq": 222.1, "dist_coil": 11}
TS = 1e-4


@pytest.fixture(scope="module")
def settled(dist_dir):
    """A run to 0.1 s with its snapshot, and the same run on to 0.2 s uninterrupted."""
    a = master.run(dist_dir, 0.1, plant_params=PLANT, controller_params=CTRL, save_state=True)
    full = master.run(dist_dir, 0.2, plant_params=PLANT, controller_params=CTRL)
    assert a.error is None and full.error is None
    return a, full


@pytest.mark.parametrize("compiled", [False, True])
def test_a_fork_with_the_snapshots_parameters_continues_the_run_bit_for_bit(dist_dir, settled, tmp_path, compiled):
    a, full = settled
    snap = pickle.loads(pickle.dumps(a.snapshot))  # as it travels to another worker process
    assert snap.k == 1000 and snap.t == pytest.approx(0.1)
    csv = tmp_path / "fork.csv.gz"
    b = master.run(dist_dir, 0.2, start=snap, csv_path=csv, csv_from=0.15, compiled=compiled)
    assert b.error is None
    assert b.t[0] == pytest.approx(0.1) and len(b.t) == 1001
    assert b.t.tobytes() == full.t[1000:].tobytes()
    for key in full.data:
        assert b[key].tobytes() == full[key][1000:].tobytes(), key
    lines = gzip.open(csv, "rt").read().splitlines()
    assert float(lines[1].split(",")[0]) == pytest.approx(0.15) and lines[-1].startswith("# complete: 501 rows")


def test_a_tuned_disturbance_acts_from_the_next_sample(dist_dir, settled):
    a, _ = settled
    amp, f = 0.3, CTRL["dist_freq"]
    b = master.run(dist_dir, 0.11, start=a.snapshot, controller_params=dict(CTRL, dist_amp=amp, ff_oa=True))
    assert b.error is None
    i_d = b["i"][:, CTRL["dist_coil"] - 1]
    # row k holds the controller's sample at t_(k-1) (the master's one sample of delay): the
    # snapshot's row is still without the disturbance, the next one the tuned generator's
    assert i_d[0] == 0.0
    for j in range(1, 50):
        t = b.t[j - 1]
        assert i_d[j] == pytest.approx(amp * math.sin(2 * math.pi * f * t), abs=1e-12), j
    # and the snapshot itself is unchanged by the fork: the same state forks again the same way
    c = master.run(dist_dir, 0.11, start=a.snapshot, controller_params=dict(CTRL, dist_amp=amp, ff_oa=True))
    assert c["q"].tobytes() == b["q"].tobytes()


def test_a_fixed_parameter_cannot_change_at_a_fork(dist_dir, settled):
    a, _ = settled
    with pytest.raises(ValueError, match="'bandwidth' is fixed, not tunable"):
        master.run(dist_dir, 0.2, start=a.snapshot, controller_params=dict(CTRL, bandwidth=12.0))
    with pytest.raises(ValueError, match="'y0' is fixed, not tunable"):
        master.run(dist_dir, 0.2, start=a.snapshot, plant_params=dict(PLANT, y0=0.0))
    with pytest.raises(ValueError, match="after stop_time"):
        master.run(dist_dir, 0.05, start=a.snapshot)


def test_tunables_the_controller_cannot_build_stop_the_step_naming_them(dist_dir, settled):
    a, _ = settled
    # modal damping needs the overactuated commutation: refused at the first step after the set
    r = master.run(dist_dir, 0.2, start=a.snapshot, controller_params=dict(CTRL, commutation=1, modal_damping=0.1))
    assert r.error is not None and r.error.which == "controller"
    assert "tunable parameters changed" in str(r.error) and "modal_damping" in str(r.error), r.error
    assert len(r.t) == 1 and r.t[0] == pytest.approx(0.1)
    # the rigid-body commutation alone builds, and goes on from the settled state
    r = master.run(dist_dir, 0.2, start=a.snapshot, controller_params=dict(CTRL, commutation=1))
    # (0.1 s after lift-off the start-up transient is still 14 um; it keeps decaying)
    err = np.abs(r["qhat"][:, :3] - r["r"][:, :3]).max(axis=1)
    assert r.error is None and err[-1] < err[0] < 2e-5


def test_the_experiments_fork_from_one_settling_per_position(dist_dir, dlpm_bin, tmp_path):
    kw = dict(realism=True, settle_s=0.3, capture_s=0.1, workers=1, kinds=("standstill",), modes=(2,),
              exps=("exp1", "exp2", "rigid"), learn_trials=0, traces=False, identify=False,
              progress=lambda line: None)
    _, forked = experiments.run_all(dist_dir, dlpm_bin, tmp_path / "a", resettle_s=0.1, **kw)
    _, rest = experiments.run_all(dist_dir, dlpm_bin, tmp_path / "b", resettle_s=0.0, **kw)
    assert set(forked) == {"settle_standstill_mode2", "standstill_mode2_exp1", "standstill_mode2_exp2",
                           "standstill_mode2_rigid"}
    assert set(rest) == set(forked) - {"settle_standstill_mode2"}
    assert all(r["error"] is None for r in forked.values())
    settle = forked["settle_standstill_mode2"]
    assert settle["rows"] == 2001 and settle["snapshot"].k == 2000
    # Exp. 1 goes on from its own settling: the run from rest, bit for bit; the rigid-body
    # baseline settles from rest in both (its switch of commutation would not settle in time)
    for exp in ("exp1", "rigid"):
        a, b = forked[f"standstill_mode2_{exp}"], rest[f"standstill_mode2_{exp}"]
        assert a["e_l2_nm"] == b["e_l2_nm"] and a["worst_map_nm"] == b["worst_map_nm"], exp
        assert a["rows"] == (2001 if exp == "exp1" else 4001) and b["rows"] == 4001
    # Exp. 2 switches its disturbance on 0.1 s before the recording instead of at rest
    a, b = forked["standstill_mode2_exp2"]["e_l2_nm"], rest["standstill_mode2_exp2"]["e_l2_nm"]
    assert a != b and abs(a - b) < 0.05 * b


def test_a_sweep_task_forks_its_three_experiments_from_one_settling(dist_dir, dlpm_json):
    choice = {m["mode"]: m for m in dlpm_json("coupling", "--modal-choice", "--half-range", "0.05", "--step", "0.005",
                                               "--max-leak", str(experiments.MAX_LEAK))["modes"]}[2]
    args = (str(dist_dir / "DLPMPlant.fmu"), str(dist_dir / "DLPMController.fmu"), "standstill", 2, choice, 3, 1.0,
            0.3, 0.1)
    forked, rest = sweep.run_task(*args, resettle_s=0.1), sweep.run_task(*args, resettle_s=0.0)
    assert forked["status"] == rest["status"] == "ok", (forked, rest)
    assert forked["exp1_nm"] == rest["exp1_nm"]  # the uninterrupted run, bit for bit
    for k in ("exp2_nm", "exp3_nm"):
        assert forked[k] != rest[k] and abs(forked[k] - rest[k]) < 0.05 * rest[k], k
    assert {"dist_amp", "ff_oa", "commutation", "modal_damping"} <= master.tunables(dist_dir / "DLPMController.fmu")


def test_the_stepped_sine_forks_from_the_levitated_plate(dist_dir, dlpm_json):
    choice = {m["mode"]: m for m in dlpm_json("coupling", "--modal-choice", "--half-range", "0.05", "--step", "0.005",
                                               "--max-leak", str(experiments.MAX_LEAK))["modes"]}[2]
    plant, ctrl = experiments.scenario("standstill", choice, "exp1", True, 2.5, 6.0)
    settled = master.run(dist_dir, 0.5, plant_params=plant, controller_params=ctrl, save_state=True)
    assert settled.error is None
    steps = (-0.02, -0.01, 0.0, 0.01)
    forked = experiments.identify_resonance(dist_dir, choice, True, steps=steps, start=settled.snapshot)
    rest = experiments.identify_resonance(dist_dir, choice, True, steps=steps)
    # 7 time constants of mode 2 (546.5 Hz in the model): 0.20 s per point instead of 0.5 s
    assert experiments.plate_zeta(dist_dir) == 0.01
    assert experiments.ident_settle_s(choice["frequency_hz"], 0.01) == pytest.approx(0.204, abs=1e-3)
    assert len(forked["points"]) == len(rest["points"]) >= 4
    assert (forked["start_s"], rest["start_s"]) == (pytest.approx(0.5), 0.0)
    assert (forked["settle_s"], rest["settle_s"]) == (pytest.approx(0.204, abs=1e-3), experiments.IDENT_SETTLE_S)
    assert forked["frequency_hz"] == pytest.approx(rest["frequency_hz"], rel=2e-4)
    assert 0.97 * choice["frequency_hz"] < forked["frequency_hz"] < 0.995 * choice["frequency_hz"]


def test_the_fork_example_runs_the_three_experiments_through_plain_fmi_calls(dist_dir, repo_root):
    out = subprocess.run([sys.executable, str(repo_root / "examples" / "fork_experiments.py"), "--dist", str(dist_dir),
                          "--settle", "0.5", "--resettle", "0.3", "--record", "0.2"],
                         capture_output=True, text=True, timeout=300)
    print(out.stdout, out.stderr)
    assert out.returncode == 0
    e = {int(k): float(v) for k, v in re.findall(r"Exp\. (\d):.*e_l2 = (\S+) nm", out.stdout)}
    assert set(e) == {1, 2, 3} and e[2] > 1000.0 and e[3] < 0.05 * e[2] and e[1] < 1.0, e
    assert float(re.search(r"reduction \(15\): (\S+) %", out.stdout).group(1)) > 95.0
