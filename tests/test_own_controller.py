"""Driving the plant with a controller that is not ours (docs/guide.md, "Your own controller"):
the nearest-copy switching helper against the coil array's own rule, the plant-only example,
`master.run` with FMUs given by path, and the interface check that names what a pair lacks."""
import json
import pathlib
import re
import shutil
import subprocess
import sys

import numpy as np
import pytest

from dlpm_cosim import master
from dlpm_cosim.switching import coil_centre, nearest_copy

REPO = pathlib.Path(__file__).resolve().parent.parent
Z0 = 0.007958543220431205  # nominal levitation height of the 325 x 350 mm plate (its z0 start value)


@pytest.mark.parametrize("x, y", [(0.0, 0.0), (0.03, -0.02), (-0.1, 0.07), (0.13125 - 0.175, 0.0),
                                  (-0.16, -0.16), (0.05, 0.105 - 0.175)])
def test_nearest_copy_is_the_coil_arrays_rule_ties_included(dlpm_json, x, y):
    # (0, 0) and the last two x or y are exactly halfway between two copies of some amplifiers
    g = dlpm_json("geometry", "--pose", f"{x},{y},{Z0},0,0,0")
    quadrants = [(c - 1) // 40 + 1 for c in g["active_coils"]]
    assert nearest_copy(x, y) == quadrants
    centres = {c["id"]: c["center"][:2] for c in g["coils"]}
    for k in (1, 9, 20, 21, 33, 40):
        for q in (1, 2, 3, 4):
            assert coil_centre(k, q) == tuple(centres[40 * (q - 1) + k])


def test_the_plant_only_example_hovers_on_the_levitation_currents(dist_dir):
    out = subprocess.run([sys.executable, str(REPO / "examples" / "plant_only.py"), "--plant",
                          str(dist_dir / "DLPMPlant.fmu"), "--time", "0.05"],
                         capture_output=True, text=True, timeout=300)
    print(out.stdout, out.stderr)
    assert out.returncode == 0
    # the minimum-norm currents of the design reference (2.07 A peak at the centre)
    assert re.search(r"levitation currents peak 2\.06\d A", out.stdout)
    drift = re.search(r"drift of the true pose q: x y z (\S+) (\S+) (\S+) nm", out.stdout)
    assert drift and max(abs(float(v)) for v in drift.groups()) < 1.0
    force = re.search(r"force (\S+) (\S+) (\S+) N, torque .*\(weight (\S+) N\)", out.stdout)
    assert abs(float(force.group(3)) - float(force.group(4))) < 1e-3
    for unit in ("[mm]", "mm", "nm", "nrad", "N", "N·m", "m·kg^0.5"):
        assert unit in out.stdout


def test_a_controller_fmu_given_by_path_closes_the_loop_as_the_default_pair(dist_dir, tmp_path):
    # another file name and folder, as a controller of one's own would have
    plant, controller = tmp_path / "APlant.fmu", tmp_path / "MyController.fmu"
    shutil.copyfile(dist_dir / "DLPMPlant.fmu", plant)
    shutil.copyfile(dist_dir / "DLPMController.fmu", controller)
    p, c = {"y0": -0.02, "realism": True}, {"y_ref": -0.02}
    # dist_dir a folder without FMUs: only the paths given can be used
    mine = master.run(tmp_path / "no-fmus-here", 0.05, plant=plant, controller=controller, plant_params=p,
                      controller_params=c)
    ours = master.run(dist_dir, 0.05, plant_params=p, controller_params=c)
    assert mine.error is None and ours.error is None
    np.testing.assert_array_equal(mine["qhat"], ours["qhat"])
    np.testing.assert_array_equal(mine["i"], ours["i"])
    assert 0.5e-3 < mine["gap"][-1][0] < 1.5e-3  # levitated (realism: 0.1 mm off where it is held)


def test_an_fmu_without_the_interface_is_refused_naming_what_it_lacks(dist_dir):
    with pytest.raises(ValueError, match=r"controller .*y\[1\] is output Real, expected input Real"):
        master.run(dist_dir, 0.01, controller=dist_dir / "DLPMPlant.fmu")
    with pytest.raises(FileNotFoundError, match="no FMU at"):
        master.run(dist_dir, 0.01, controller=dist_dir / "NoSuch.fmu")


class _Var:
    def __init__(self, causality, type_):
        self.causality, self.type = causality, type_


def test_a_controller_with_only_the_interface_records_what_it_has():
    # a foreign controller: y in, i and sel out, nothing else
    ctrl = {n: _Var("input", "Real") for n in master.indexed("y", 9)}
    ctrl.update({n: _Var("output", "Real") for n in master.indexed("i", 40)})
    ctrl.update({n: _Var("output", "Integer") for n in master.indexed("sel", 40)})
    master.check_contract("controller", ctrl)
    plant = {n: _Var("output", "Real") for key, unit, names in master.RECORDED if unit == "plant" for n in names}
    plant.update({n: _Var("input", "Real") for n in master.indexed("i", 40)})
    plant.update({n: _Var("input", "Integer") for n in master.indexed("sel", 40)})
    master.check_contract("plant", plant)
    keys = [k for k, _, _ in master.layout(plant, ctrl)]
    assert keys == ["y", "zaux", "q", "qf", "gap", "offset_meas", "qm", "W", "i"]
    cols, names = master._columns(master.CSV_DEFAULT, master.layout(plant, ctrl))
    assert "qhat[1]" not in names and len(cols) == 9 + 25 + 6 + 9 + 1
    del ctrl["sel[40]"]
    with pytest.raises(ValueError, match=r"sel\[40\] missing"):
        master.check_contract("controller", ctrl)


def test_dlpm_cosim_imports_from_anywhere_without_pythonpath(tmp_path):
    env = {k: v for k, v in __import__("os").environ.items() if k != "PYTHONPATH"}
    out = subprocess.run([sys.executable, "-c", "import dlpm_cosim, json; print(json.dumps(dlpm_cosim.__file__))"],
                         cwd=tmp_path, env=env, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert pathlib.Path(json.loads(out.stdout)).parent == REPO / "python" / "dlpm_cosim"


def _parameters_of(xml):
    """name -> start value (as the Python type of `master.OWN_CONTROLLER_PARAMETERS`) of the
    parameters of a model description."""
    import xml.etree.ElementTree as ET

    out = {}
    for v in ET.parse(xml).getroot().iter("ScalarVariable"):
        if v.get("causality") == "parameter":
            (t,) = list(v)
            start = t.get("start", "")
            out[v.get("name")] = {"Real": float, "Integer": int, "String": str,
                                  "Boolean": lambda s: s == "true"}[t.tag](start)
    return out


def test_our_controllers_parameters_are_those_the_master_skips_for_a_controller_of_your_own():
    assert master.OWN_CONTROLLER_PARAMETERS == _parameters_of(REPO / "modelDescription" / "DLPMController.xml")
    assert set(master.NEEDED) | set(master.DISTURBANCE) <= set(master.OWN_CONTROLLER_PARAMETERS)


def _foreign(*extra):
    """The variables of a controller with the contract and the parameters `extra` only."""
    ctrl = {n: _Var("input", "Real") for n in master.indexed("y", 9)}
    ctrl.update({n: _Var("output", "Real") for n in master.indexed("i", 40)})
    ctrl.update({n: _Var("output", "Integer") for n in master.indexed("sel", 40)})
    ctrl.update({n: _Var("parameter", "Real") for n in extra})
    return ctrl


def test_a_controller_of_your_own_gets_what_it_declares_the_disturbance_from_the_master_and_one_refusal():
    params = {"x_ref": 0.01, "y_ref": -0.02, "commutation": 2, "nf_ctrl": 4, "dist_amp": 0.3, "dist_freq": 215.0,
              "dist_coil": 11, "amplifier_bandwidth": 5000.0}
    a = master.adapt_controller_params(_foreign("x_ref", "y_ref"), params)
    assert a.params == {"x_ref": 0.01, "y_ref": -0.02} and not a.refused
    assert sorted(a.skipped) == ["amplifier_bandwidth", "commutation", "dist_amp", "dist_coil", "dist_freq", "nf_ctrl"]
    assert a.disturbance == (0.3, 215.0, 11)
    # a controller with its own generator gets the parameters, the master adds nothing
    own = master.adapt_controller_params(_foreign("dist_amp", "dist_freq", "dist_coil"), params)
    assert own.disturbance is None and own.params["dist_amp"] == 0.3
    # unknown names stay for `run` to report; what an experiment needs and the master cannot supply is refused
    many = master.adapt_controller_params(_foreign(), dict(params, ff_oa=True, commutation=1, traj_dx=0.1, gain=2))
    assert many.params == {"gain": 2}
    assert sorted(many.refused) == ["commutation", "ff_oa", "traj_dx"]
    text = master.refusal("My.fmu", many.refused)
    assert text.count("\n") == 0 and all(f"{n}=" in text for n in ("ff_oa", "commutation", "traj_dx"))
    # the start values of NEEDED are the experiments without them: not refused
    assert not master.adapt_controller_params(_foreign(), {"ff_oa": False, "commutation": 2}).refused
