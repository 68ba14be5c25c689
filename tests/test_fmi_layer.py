"""The FMI layer end to end through fmpy: validation, the Dahlquist test model against its
analytic solution, misuse cases through a real master, FMU states, and the docs/design.md §5
interface contract of the two DLPM FMUs."""
import ctypes
import math

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from fmu_util import Slave, raw_call

FMUS = ["DLPMPlant", "DLPMController", "Dahlquist"]


@pytest.mark.parametrize("name", FMUS)
def test_fmpy_validate_finds_no_problems(dist_dir, name):
    problems = validate_fmu(str(dist_dir / f"{name}.fmu"))
    assert problems == [], problems


def test_dahlquist_matches_its_analytic_solution_in_simulate_fmu(dist_dir):
    res = simulate_fmu(str(dist_dir / "Dahlquist.fmu"), stop_time=10.0, output_interval=0.1,
                       start_values={"k": -0.7, "x0": 2.0}, output=["x"])
    t, x = res["time"], res["x"]
    assert len(t) == 101
    exact = 2.0 * np.exp(-0.7 * t)
    assert np.max(np.abs(x - exact) / exact) < 1e-9


def test_dahlquist_with_variable_steps_stays_exact(dist_dir):
    s = Slave(dist_dir / "Dahlquist.fmu")
    s.init()
    t = 0.0
    for h in [0.1, 0.013, 0.5, 1e-4, 2.0, 0.25]:
        s.fmu.doStep(t, h)
        t += h
        assert abs(s.real("x") - math.exp(-t)) <= 1e-12 * math.exp(-t)
    s.close()


def test_misuse_through_fmpy_gets_an_error_and_a_message_and_the_run_goes_on(dist_dir):
    s = Slave(dist_dir / "Dahlquist.fmu")
    with pytest.raises(FMICallException) as e:
        s.fmu.doStep(0.0, 0.1)
    assert e.value.status == 3
    assert "fmi2DoStep: not allowed in state instantiated" in s.rec.last()
    s.init()
    cases = [
        (lambda: s.fmu.setReal([s.vr["k"]], [float("nan")]), "value must be finite"),
        (lambda: s.fmu.setReal([s.vr["k"]], [1e9]), "above its maximum"),
        (lambda: s.fmu.setReal([s.vr["x"]], [1.0]), "cannot be set in state stepComplete"),
        (lambda: s.fmu.getReal([12345]), "unknown value reference 12345"),
        (lambda: s.fmu.getReal([s.vr["steps"]]), "is Integer `steps`, not a Real"),
        (lambda: s.fmu.doStep(0.0, -1.0), "communicationStepSize must be finite and > 0"),
        (lambda: s.fmu.doStep(5.0, 0.1), "does not match the FMU's time"),
        (lambda: s.fmu.deSerializeFMUstate(b"\x00garbage" * 8), "magic"),
        (lambda: s.fmu.exitInitializationMode(), "not allowed in state stepComplete"),
    ]
    for call, message in cases:
        s.rec.clear()
        with pytest.raises(FMICallException):
            call()
        assert message in s.rec.last(), (message, s.rec.messages)
    s.fmu.doStep(0.0, 1.0)
    assert abs(s.real("x") - math.exp(-1.0)) < 1e-15
    s.fmu.terminate()
    assert raw_call(s, "fmi2Terminate") == 3
    assert "fmi2Terminate: not allowed in state terminated" in s.rec.last()
    s.fmu.reset()
    s.init()
    s.fmu.doStep(0.0, 1.0)
    assert abs(s.real("x") - math.exp(-1.0)) < 1e-15
    s.fmu.freeInstance()


def test_serialized_state_continues_bit_for_bit_in_another_instance(dist_dir):
    a = Slave(dist_dir / "Dahlquist.fmu", "a")
    a.init(k=-0.3)
    t = 0.0
    for _ in range(7):
        a.fmu.doStep(t, 0.01)
        t += 0.01
    blob = a.fmu.serializeFMUstate(a.fmu.getFMUstate())
    ref = []
    for k in range(20):
        a.fmu.doStep(t + k * 0.01, 0.01)
        ref.append(a.real("x"))
    b = Slave(dist_dir / "Dahlquist.fmu", "b")
    b.fmu.setFMUstate(b.fmu.deSerializeFMUstate(blob))
    got = []
    for k in range(20):
        b.fmu.doStep(t + k * 0.01, 0.01)
        got.append(b.real("x"))
    assert [x.hex() for x in got] == [x.hex() for x in ref]
    a.close()
    b.close()


CONTRACT = {
    "DLPMPlant": {
        "input": {"i": (40, "Real", "A"), "sel": (40, "Integer", None)},
        "output": {"y": (9, "Real", "m"), "zaux": (25, "Real", "m"), "q": (6, "Real", None), "qf": (9, "Real", None),
                   "W": (6, "Real", None), "Ff": (9, "Real", None), "gap": (0, "Real", "m")},
        "parameter": ["x0", "y0", "z0", "seed", "noise_lifm", "zeta", "config"],
    },
    "DLPMController": {
        "input": {"y": (9, "Real", "m")},
        "output": {"i": (40, "Real", "A"), "sel": (40, "Integer", None), "qhat": (6, "Real", None), "r": (6, "Real", None),
                   "What": (6, "Real", None), "Ffhat": (9, "Real", None)},
        "parameter": ["commutation", "nf_ctrl", "ff_oa", "dist_amp", "dist_freq", "dist_coil", "bandwidth", "x_ref",
                      "y_ref", "z_ref", "traj_dx", "v_max", "a_max", "j_max", "s_max", "t_move", "config"],
    },
}


@pytest.mark.parametrize("name", ["DLPMPlant", "DLPMController"])
def test_interface_contract_of_design_section_5(dist_dir, name):
    md = read_model_description(str(dist_dir / f"{name}.fmu"))
    by_name = {v.name: v for v in md.modelVariables}
    c = CONTRACT[name]
    for causality in ["input", "output"]:
        for base, (n, typ, unit) in c[causality].items():
            names = [base] if n == 0 else [f"{base}[{k}]" for k in range(1, n + 1)]
            for nm in names:
                v = by_name[nm]
                assert v.causality == causality and v.type == typ, nm
                if unit:
                    # The unit comes through the variable's declaredType (a SimpleType per quantity).
                    declared = v.unit or (v.declaredType.unit if v.declaredType else None)
                    assert declared == unit, (nm, declared)
                assert v.description, nm
    for p in c["parameter"]:
        assert by_name[p].causality == "parameter", p
    assert md.coSimulation.canHandleVariableCommunicationStepSize
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
    assert float(md.defaultExperiment.stepSize) == 1e-4


# What the layer checks on every set, as a tool reads it from the description (through the
# variable's declaredType: fmi-schema's ScalarVariable has no min/max of its own).
RANGES = {
    "DLPMPlant": {"i[1]": (-10, 10), "i[40]": (-10, 10), "sel[7]": (0, 4), "x0": (-0.2, 0.2), "z0": (0, 0.05)},
    "DLPMController": {"commutation": (1, 2), "nf_ctrl": (0, 9), "nf_est": (0, 3), "dist_coil": (0, 40),
                       "x_ref": (-0.2, 0.2), "switch_hysteresis": (0, 0.0008)},
}


@pytest.mark.parametrize("name", ["DLPMPlant", "DLPMController"])
def test_declared_ranges_reach_the_model_description(dist_dir, name):
    md = read_model_description(str(dist_dir / f"{name}.fmu"))
    by_name = {v.name: v for v in md.modelVariables}
    for var, (lo, hi) in RANGES[name].items():
        t = by_name[var].declaredType
        assert t is not None and (float(t.min), float(t.max)) == (lo, hi), (var, t and (t.min, t.max))
    # every parameter's start lies in its range
    for v in md.modelVariables:
        t = v.declaredType
        if v.causality == "parameter" and t is not None and t.min is not None and v.start is not None:
            assert float(t.min) <= float(v.start) <= float(t.max), (v.name, v.start, t.min, t.max)


@pytest.mark.parametrize("name", ["DLPMPlant", "DLPMController"])
def test_dlpm_fmus_run_in_simulate_fmu(dist_dir, name):
    res = simulate_fmu(str(dist_dir / f"{name}.fmu"), stop_time=0.01)
    assert len(res) == 101
