"""The reference results beside each FMU (fmu-plant/reference/, fmu-controller/reference/, as
modelica/Reference-FMUs keeps them): each FMU alone on its committed input file and start
values must give its committed outputs within `reference.TOL_BY_UNIT`, through this project's
replay loop and through fmpy's own `simulate_fmu` (what a user of another tool does); and on
the build under test, each FMU alone on what the pair gave it in closed loop must reproduce
that closed loop bit for bit (what makes the two files a faithful cut of the pair).

The tolerances and the measurements behind them: `python/dlpm_cosim/reference.py` and the
folders' README.md. A failure names the columns furthest beyond their tolerance; after an
intended change of the model, `cargo xtask reference-results` regenerates the files.
"""
import json

import numpy as np
import pytest

from dlpm_cosim import reference

MODELS = ("DLPMPlant", "DLPMController")


@pytest.fixture(scope="module")
def committed(repo_root):
    return {m: reference.load(repo_root, m) for m in MODELS}


def test_the_files_are_small_cover_the_scenario_and_name_the_fmus_variables(dist_dir, repo_root, committed):
    from fmpy import read_model_description

    for model in MODELS:
        sc, in_names, inputs, out_names, t_ref, ref = committed[model]
        for p in reference.here(repo_root, model).iterdir():
            assert p.stat().st_size < 1_000_000, p
        assert (reference.here(repo_root, model) / "README.md").exists()
        var = {v.name: v for v in read_model_description(str(dist_dir / sc["fmu"])).modelVariables}
        assert all(var[n].causality == "input" for n in in_names), model
        assert all(var[n].causality == "output" for n in out_names), model
        assert all(var[n].causality == "parameter" for n in sc["start_values"]), model
        n = int(round(sc["stop_time"] / sc["step_size"]))
        _, t_in, _ = reference.read_csv(reference.here(repo_root, model) / sc["input"])
        # exactly the communication points k·h a tool computes, so that no tool interpolates
        assert np.array_equal(t_in, np.arange(n + 1) * sc["step_size"]), model
        thin = int(round(sc["reference_interval"] / sc["step_size"]))
        assert np.array_equal(t_ref, (np.arange(n + 1) * sc["step_size"])[::thin]), model
    # one scenario: the two FMUs' files are the two halves of the same closed loop
    plant, ctrl = committed["DLPMPlant"], committed["DLPMController"]
    assert plant[0]["stop_time"] == ctrl[0]["stop_time"] and plant[0]["step_size"] == ctrl[0]["step_size"]
    y_cols = [plant[3].index(f"y[{k}]") for k in range(1, 10)]
    thin = int(round(plant[0]["reference_interval"] / plant[0]["step_size"]))
    assert np.array_equal(ctrl[2][::thin], plant[5][:, y_cols]), \
        "the controller's readings are not the plant's reference y: files of two different runs"
    i_cols = [ctrl[3].index(f"i[{k}]") for k in range(1, 41)]
    # the plant was handed the controller's currents at the input file's 9 digits
    handed = reference.quantise(ctrl[5][:, i_cols].ravel()).reshape(-1, 40)
    assert np.array_equal(plant[2][::thin, :40], handed), \
        "the plant's currents are not the controller's reference i: files of two different runs"


@pytest.mark.parametrize("model", MODELS)
def test_each_fmu_alone_on_its_input_file_gives_its_reference(dist_dir, committed, model):
    sc, in_names, inputs, out_names, t_ref, ref = committed[model]
    fmu = dist_dir / sc["fmu"]
    got = reference.replay(fmu, sc["start_values"], in_names, inputs, out_names, sc["stop_time"], sc["step_size"])
    thin = int(round(sc["reference_interval"] / sc["step_size"]))
    rows, ok = reference.compare(fmu, out_names, got[::thin], ref, t_ref)
    print(f"{model}: bit-identical to the reference: {np.array_equal(got[::thin], ref)}; "
          f"closest to the tolerance: {reference.worst(rows, 3)}")
    assert ok, f"{model} departs from its reference: {reference.worst(rows)}"


@pytest.mark.parametrize("model", MODELS)
def test_fmpy_simulate_fmu_on_the_files_gives_the_reference(dist_dir, repo_root, committed, model):
    # what a user does in another tool: the FMU, the start values, the input CSV as it is
    from fmpy import simulate_fmu
    from fmpy.util import read_csv

    sc, in_names, inputs, out_names, t_ref, ref = committed[model]
    fmu = dist_dir / sc["fmu"]
    # simulate_fmu communicates at its output interval: the step, thinned afterwards
    r = simulate_fmu(str(fmu), start_time=sc["start_time"], stop_time=sc["stop_time"], step_size=sc["step_size"],
                     output_interval=sc["step_size"], start_values=sc["start_values"],
                     input=read_csv(reference.here(repo_root, model) / sc["input"]), output=out_names)
    thin = int(round(sc["reference_interval"] / sc["step_size"]))
    r = r[::thin]
    assert np.array_equal(r["time"], t_ref)
    got = np.column_stack([r[n] for n in out_names])
    rows, ok = reference.compare(fmu, out_names, got, ref, t_ref)
    # fmpy steps by t_{k+1} - t_k, which is 1e-4 only to the last bits: the plant integrates
    # over that, so its outputs may differ from the reference's in the last bits
    print(f"{model} through simulate_fmu: closest to the tolerance: {reference.worst(rows, 3)}")
    assert ok, f"{model} through simulate_fmu departs from its reference: {reference.worst(rows)}"


def test_each_fmu_alone_on_what_the_pair_gave_it_reproduces_the_closed_loop(dist_dir, committed):
    # On one build, bit for bit: the replay's set-up and order are the closed loop's, so the
    # input files cut the pair without changing either half.
    sc_p, sc_c = committed["DLPMPlant"][0], committed["DLPMController"][0]
    stop, h = sc_p["stop_time"], sc_p["step_size"]
    rec = reference.closed_loop(dist_dir, sc_p["start_values"], sc_c["start_values"], stop, h)
    for model, sc, in_names, key in (("DLPMPlant", sc_p, reference.PLANT_IN, "plant"),
                                     ("DLPMController", sc_c, reference.CTRL_IN, "ctrl")):
        out_names = reference.PLANT_OUT if key == "plant" else reference.CTRL_OUT
        got = reference.replay(dist_dir / sc["fmu"], sc["start_values"], in_names, rec[f"{key}_in"], out_names, stop, h)
        if not np.array_equal(got, rec[f"{key}_out"]):
            diff = dict(zip(out_names, np.max(np.abs(got - rec[f"{key}_out"]), axis=0)))
            pytest.fail(f"{model} alone differs from the closed loop: {({n: d for n, d in diff.items() if d})}")
    # Not compared with the committed files: in closed loop a last-bit difference is fed back
    # through the f32 interpolation of the coupling tables and grows (one ulp of the initial y:
    # 1.6e-11 m, 8.5e-8 N in the 0.1 s), which is why each reference is of one FMU alone.


def test_the_scenario_files_say_what_the_readme_says(repo_root, committed):
    # the README quotes the scenario; the JSON files are what the tests run
    for model in MODELS:
        text = (reference.here(repo_root, model) / "README.md").read_text()
        sc = committed[model][0]
        for key, value in sc["start_values"].items():
            shown = json.dumps(value)
            assert f"`{key}` = {shown}" in text, \
                f"{model}/README.md does not say `{key}` = {shown} (the scenario file's value): update it"
