"""Parameters into the packaged pair: `dlpm_cosim.ssp_parameters` (a dict for fmpy's SSP
runner, checked against the SSP's FMUs) and the container FMU's exposed `config` strings,
parameters and outputs (controller.i, controller.sel), through `fmpy.simulate_fmu`."""
import json

import numpy as np
import pytest

from dlpm_cosim import assemble, ssp_parameters

Z0 = 0.007958543220431205  # nominal levitation height of the 325 x 350 mm plate (its z0 start value)


def packaged(dist_dir, name, build):
    """dist/dlpm.ssp and dist/DLPMSystem.fmu when newer than both FMUs, else built here."""
    p = dist_dir / name
    fmus = [dist_dir / "DLPMPlant.fmu", dist_dir / "DLPMController.fmu"]
    if p.exists() and all(p.stat().st_mtime >= f.stat().st_mtime for f in fmus):
        return p
    return build()


@pytest.fixture(scope="module")
def ssp(dist_dir, tmp_path_factory):
    return packaged(dist_dir, "dlpm.ssp", lambda: assemble.make_ssp(dist_dir, tmp_path_factory.mktemp("ssp") / "dlpm.ssp"))


@pytest.fixture(scope="module")
def container(dist_dir, tmp_path_factory):
    return packaged(dist_dir, "DLPMSystem.fmu", lambda: assemble.make_container(
        dist_dir, tmp_path_factory.mktemp("container") / "DLPMSystem.fmu", **assemble.container_defaults(dist_dir)))


def values(ps):
    # with the types: True == 1 in Python, but fmpy's runner would get a bool, not the 1 of an SSP
    return {p.name: (p.value, type(p.value)) for p in ps.parameters}


def test_ssp_parameters_takes_a_dict_and_converts_booleans(ssp):
    given = {"plant.realism": True, "controller.ff_oa": "false", "controller.dist_coil": 11.0, "plant.x0": 0}
    assert values(ssp_parameters(given, ssp=ssp)) == {"plant.realism": (1, int), "controller.ff_oa": (0, int),
                                                      "controller.dist_coil": (11, int), "plant.x0": (0.0, float)}
    # without the file only the Booleans are converted (fmpy's runner sets a Boolean to value != 0)
    assert values(ssp_parameters({"controller.ff_oa": False, "plant.y0": -0.02})) == {
        "controller.ff_oa": (0, int), "plant.y0": (-0.02, float)}


@pytest.mark.parametrize("given, error, needle", [
    ({"controller.y_reff": 0.0}, KeyError, "nearest: ['y_ref'"),
    ({"ctrl.y_ref": 0.0}, KeyError, "no component 'ctrl'"),
    ({"y_ref": 0.0}, KeyError, "component.variable"),
    ({"controller.ff_oa": "yes"}, ValueError, "Boolean"),
    ({"plant.x0": "0.1"}, ValueError, "number"),
    ({"controller.nf_ctrl": 2.5}, ValueError, "whole number"),
    ({"plant.config": "p.json"}, ValueError, "container"),
    ({"plant.gap": 0.001}, ValueError, "output"),
])
def test_ssp_parameters_refuses_what_fmpy_would_ignore_or_misread(ssp, given, error, needle):
    with pytest.raises(error, match=None) as e:
        ssp_parameters(given, ssp=ssp)
    assert needle in str(e.value)


def test_a_dict_of_parameters_reaches_the_ssp_run(ssp):
    from fmpy.ssp.simulation import simulate_ssp

    ps = ssp_parameters({"plant.y0": -0.02, "controller.y_ref": -0.02, "controller.ff_oa": True}, ssp=ssp)
    r = simulate_ssp(str(ssp), stop_time=0.01, step_size=1e-4, parameter_set=ps)
    assert abs(r["controller.r[2]"][-1] + 0.02) < 1e-12 and abs(r["plant.q[2]"][-1] + 0.02) < 1e-5


def test_the_container_takes_plant_config_and_exposes_the_controllers_currents(container, tmp_path):
    from fmpy import simulate_fmu

    # the plate where the controller holds it only through the config file: without it the plant
    # would start at y = 0 and its first step would find coils outside its tables
    cfg = tmp_path / "plant.json"
    cfg.write_text(json.dumps({"initial_pose": [0.0, -0.02, Z0, 0.0, 0.0, 0.0]}))
    out = ["plant.gap", "plant.q[2]"] + [f"controller.i[{k}]" for k in range(1, 41)] + ["controller.sel[9]"]
    r = simulate_fmu(str(container), stop_time=0.02, step_size=1e-4, output_interval=1e-4, validate=True,
                     start_values={"plant.config": str(cfg), "controller.y_ref": -0.02}, output=out)
    assert abs(r["plant.q[2]"][-1] + 0.02) < 1e-6 and abs(r["plant.gap"][-1] - 1e-3) < 2e-6
    i = np.column_stack([r[f"controller.i[{k}]"] for k in range(1, 41)])
    assert 1.5 < np.abs(i[-1]).max() < 3.0  # the levitation currents, ~2 A peak
    assert r["controller.sel[9]"][-1] == 4  # y < 0: amplifier 9's copy in quadrant 4


def test_the_container_exposes_both_configs_and_every_parameter(container, dist_dir):
    from fmpy import read_model_description

    names = {v.name: v for v in read_model_description(str(container)).modelVariables}
    for comp, fmu in (("plant", "DLPMPlant.fmu"), ("controller", "DLPMController.fmu")):
        for v in read_model_description(str(dist_dir / fmu)).modelVariables:
            if v.causality == "parameter":
                assert f"{comp}.{v.name}" in names, f"{comp}.{v.name}"
    assert names["controller.config"].type == "String" and names["plant.config"].type == "String"
    assert names["controller.i[40]"].causality == "output" and names["controller.sel[1]"].type == "Integer"
