"""The controller FMU's exposed design (calculatedParameters kp, ki, kd, f_p, f_lp, zeta_lp,
plant_gain per DOF), read through fmpy in initialisation mode, rebuilt into C(s) with
python-control and closed around the rigid-body plant 1/(m s²): crossover at the requested
bandwidth ±3 %, phase margin ≥ 30°, stable closed loop, and the FMU's own phase margin agrees."""
import math

import control as ct
import numpy as np
import pytest

from fmu_util import Slave

DOFS = ["x", "y", "z", "rx", "ry", "rz"]


def exposed(slave):
    names = ["plant_gain", "kp", "ki", "kd", "f_p", "f_lp", "zeta_lp", "phase_margin"]
    return {n: [slave.real(f"{n}[{k}]") for k in range(1, 7)] for n in names}


@pytest.mark.parametrize("bandwidth", [9.5, 14.0])
def test_exposed_gains_give_the_requested_crossover_and_margin(dist_dir, bandwidth):
    s = Slave(dist_dir / "DLPMController.fmu")
    s.fmu.setupExperiment(startTime=0.0)
    s.set("bandwidth", bandwidth)
    s.fmu.enterInitializationMode()
    d = exposed(s)
    s.fmu.exitInitializationMode()
    s.close()
    sys_s = ct.tf("s")
    for k, name in enumerate(DOFS):
        m = d["plant_gain"][k]
        assert m > 0
        wp = 2 * math.pi * d["f_p"][k]
        wlp = 2 * math.pi * d["f_lp"][k]
        z = d["zeta_lp"][k]
        c = (d["kp"][k] + d["ki"][k] / sys_s + d["kd"][k] * sys_s / (1 + sys_s / wp)) * wlp**2 / (
            sys_s**2 + 2 * z * wlp * sys_s + wlp**2)
        loop = c * (1 / (m * sys_s**2))
        gm, pm, wg, wc = ct.margin(loop)
        fc = wc / (2 * math.pi)
        assert abs(fc - bandwidth) / bandwidth < 0.03, (name, fc)
        assert pm >= 30.0, (name, pm)
        assert abs(pm - d["phase_margin"][k]) < 0.1, (name, pm, d["phase_margin"][k])
        cl = ct.feedback(loop, 1)
        assert np.all(np.real(ct.poles(cl)) < 0), name


def test_a_bad_bandwidth_is_refused_naming_it(dist_dir):
    s = Slave(dist_dir / "DLPMController.fmu")
    with pytest.raises(Exception):
        s.set("bandwidth", -1.0)
    assert "bandwidth" in s.rec.last() and "minimum" in s.rec.last()
    s.fmu.freeInstance()
