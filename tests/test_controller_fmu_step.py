"""The controller FMU's doStep through fmpy, fed the nine interferometer readings of a levitated
plate at rest (rigid plate, no noise: beam along axis a reads the plate's translation along a,
so y = [x x x y y y z z z]).

Claims: the outputs are finite, `sel` is a valid quadrant per amplifier, q̂ is the pose, the
wrench demand is the weight, and the currents levitate the plate: Σ_k i_k·W_k with W_k the wrench
per ampere of coil copy (k, sel[k]) from the DIRECT model (`dlpm force`, independent of the
tables the FMU commutates with) equals [0 0 m·g 0 0 0] within the tables' interpolation budget.
Also: the sample-grid rule for h ≠ T_s, FMU state round trips, and config errors naming the key.

The FMU needs the nominal coupling tables: shipped in its resources/, else from the cache
directory (DLPM_CACHE_DIR, else ~/.cache/dlpm), built there (~90 s) if missing.
"""
import ctypes
import json
import math
import subprocess

import numpy as np
import pytest

from fmu_util import Slave, raw_call

TS = 1e-4
G = 9.80665
X, Y = 0.05, -0.04


def names(base, n):
    return [f"{base}[{k}]" for k in range(1, n + 1)]


def readings(x, y, z):
    return [x] * 3 + [y] * 3 + [z] * 3


class Ctrl:
    def __init__(self, dist_dir, **params):
        self.s = Slave(dist_dir / "DLPMController.fmu")
        self.s.init(**params)
        self.fmu = self.s.fmu
        self.vr = self.s.vr

    def set_y(self, y):
        self.fmu.setReal([self.vr[n] for n in names("y", 9)], y)

    def reals(self, base, n):
        return np.array(self.fmu.getReal([self.vr[m] for m in names(base, n)]))

    def sel(self):
        return list(self.fmu.getInteger([self.vr[m] for m in names("sel", 40)]))

    def outputs(self):
        return {
            "i": self.reals("i", 40),
            "sel": self.sel(),
            "qhat": self.reals("qhat", 6),
            "r": self.reals("r", 6),
            "What": self.reals("What", 6),
            "Wpred": self.reals("Wpred", 6),
            "Ffpred": self.reals("Ffpred", 9),
        }

    def close(self):
        self.s.close()


@pytest.fixture(scope="module")
def geometry(dlpm_json):
    return dlpm_json("geometry")


def test_a_levitated_plate_at_rest_gets_the_currents_that_carry_its_weight(dist_dir, dlpm_bin, geometry):
    c = Ctrl(dist_dir, x_ref=X, y_ref=Y)
    z = c.s.real("z_ref")
    c.set_y(readings(X, Y, z))
    t = 0.0
    for _ in range(10):
        c.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=TS)
        t += TS
    o = c.outputs()
    c.close()
    assert all(np.isfinite(v).all() for k, v in o.items() if k != "sel")
    assert all(s in (1, 2, 3, 4) for s in o["sel"])
    np.testing.assert_allclose(o["qhat"], [X, Y, z, 0, 0, 0], atol=1e-12)
    np.testing.assert_allclose(o["r"], [X, Y, z, 0, 0, 0], atol=0)
    mg = geometry["plate"]["mass_kg"] * G
    weight = np.array([0, 0, mg, 0, 0, 0])
    # Zero error: feedback silent, the demand is the weight (feedforward).
    np.testing.assert_allclose(o["What"], weight, atol=1e-6)
    # The FMU's own model: the currents deliver it and zero forces on modes 1..4 (nf_ctrl = 4).
    np.testing.assert_allclose(o["Wpred"], weight, atol=1e-9 * mg)
    assert np.abs(o["Ffpred"][:4]).max() < 1e-9
    assert 0.1 < np.abs(o["i"]).max() < 5.0, o["i"]

    # Independent check with the direct (reference) force model, coil by coil.
    coil_id = {(c["amplifier"], c["quadrant"]): c["id"] for c in geometry["coils"]}
    pose = f"{X},{Y},{z},0,0,0"
    w_direct = []
    for k in range(40):
        out = subprocess.run(
            [str(dlpm_bin), "force", "--pose", pose, "--coil", str(coil_id[(k + 1, o["sel"][k])]),
             "--json", "--threads", "1"],
            check=True, capture_output=True, text=True)
        w_direct.append(json.loads(out.stdout)["wrench_per_A"])
    w_direct = np.array(w_direct)  # 40 × 6
    w = o["i"] @ w_direct
    # Budget: the tables interpolate each coil's outputs within 0.2 % of their peak
    # (docs/coupling.md), so |ΔW_o| ≤ 2e-3 · Σ_k |i_k| · peak_o, peak_o ≈ max_k |W_ok|.
    bound = 2e-3 * np.abs(o["i"]).sum() * np.abs(w_direct).max(axis=0)
    print("direct-model wrench of the currents", w, "budget", bound)
    assert np.all(np.abs(w - weight) <= bound), (w, bound)
    assert abs(w[2] - mg) < 1e-3 * mg


def test_one_step_of_ten_samples_equals_ten_steps_and_half_samples_hold_the_outputs(dist_dir):
    y = readings(X + 2e-6, Y - 1e-6, 0.0)
    a = Ctrl(dist_dir, x_ref=X, y_ref=Y)
    y[6:] = [a.s.real("z_ref") + 3e-6] * 3
    a.set_y(y)
    for k in range(10):
        a.fmu.doStep(currentCommunicationPoint=k * TS, communicationStepSize=TS)
    b = Ctrl(dist_dir, x_ref=X, y_ref=Y)
    b.set_y(y)
    b.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=10 * TS)
    oa, ob = a.outputs(), b.outputs()
    for k in oa:
        assert np.array_equal(oa[k], ob[k]), k
    # h = T_s/2: the sample at 0 runs in the first step, none in the second (outputs held),
    # the next at T_s.
    h = Ctrl(dist_dir, x_ref=X, y_ref=Y)
    h.set_y(y)
    h.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=TS / 2)
    first = h.outputs()
    h.fmu.doStep(currentCommunicationPoint=TS / 2, communicationStepSize=TS / 2)
    held = h.outputs()
    h.fmu.doStep(currentCommunicationPoint=TS, communicationStepSize=TS / 2)
    nxt = h.outputs()
    assert np.array_equal(first["i"], held["i"])
    assert not np.array_equal(first["i"], nxt["i"])
    for c in (a, b, h):
        c.close()


def test_fmu_state_get_set_and_serialize_continue_bit_identically(dist_dir):
    c = Ctrl(dist_dir, x_ref=X, y_ref=Y, dist_coil=7, dist_amp=0.3, dist_freq=226.5, ff_oa=True)
    z = c.s.real("z_ref")
    t = 0.0

    def run(n, t0):
        out = []
        for k in range(n):
            s = math.sin(2 * math.pi * 50 * (t0 + k * TS))
            c.set_y(readings(X + 1e-6 * s, Y, z - 2e-6 * s))
            c.fmu.doStep(currentCommunicationPoint=t0 + k * TS, communicationStepSize=TS)
            out.append(c.outputs())
        return out

    run(20, t)
    t = 20 * TS
    state = c.fmu.getFMUstate()
    blob = c.fmu.serializeFMUstate(state)
    first = run(15, t)
    c.fmu.setFMUstate(state)
    again = run(15, t)
    c.fmu.setFMUstate(c.fmu.deSerializeFMUstate(blob))
    third = run(15, t)
    for a, b, d in zip(first, again, third):
        for k in a:
            assert np.array_equal(a[k], b[k]) and np.array_equal(a[k], d[k]), k
    # The disturbance amplifier carries exactly i_d = 0.3 sin(2π·226.5·t_k).
    t_last = t + 14 * TS
    assert first[-1]["i"][6] == pytest.approx(0.3 * math.sin(2 * math.pi * 226.5 * t_last), abs=1e-15)
    c.fmu.freeFMUstate(state)
    c.close()


def test_a_config_file_overrides_keys_and_a_bad_key_is_an_error_naming_it(dist_dir, tmp_path):
    good = tmp_path / "ctrl.toml"
    good.write_text('commutation = "rigid_body"\nbandwidth = 12.0\n')
    c = Ctrl(dist_dir, config=str(good))
    # The calculated design follows the file's bandwidth.
    assert c.s.real("kp[1]") > 0
    kp12 = c.s.real("kp[1]")
    c.close()
    c = Ctrl(dist_dir, bandwidth=12.0)
    assert c.s.real("kp[1]") == kp12
    c.close()
    bad = tmp_path / "bad.json"
    bad.write_text('{"nf_ctrl": 4, "dist_ampl": 0.3}')
    s = Slave(dist_dir / "DLPMController.fmu")
    s.fmu.setupExperiment(startTime=0.0)
    s.set("config", str(bad))
    s.fmu.enterInitializationMode()
    with pytest.raises(Exception):
        s.fmu.exitInitializationMode()
    assert "dist_ampl" in s.rec.last() and "unknown" in s.rec.last(), s.rec.last()
    s.fmu.freeInstance()


def test_a_failed_rank_condition_is_one_warning_with_the_pose_and_the_step_goes_on(dist_dir, tmp_path):
    cfg = tmp_path / "rank.json"
    # Above the real Γ̂_ext's σ_min/σ_max (0.52 here on the 325 x 350 mm plate; any
    # Γ̂_ext that is not a scaled isometry is below 0.99): the rank condition (11) fails.
    cfg.write_text('{"rcond_min": 0.99}')
    c = Ctrl(dist_dir, config=str(cfg))
    z = c.s.real("z_ref")
    c.set_y(readings(0.0, 0.0, z))
    c.s.rec.clear()
    statuses = []
    for k in range(3):
        statuses.append(raw_call(c.s, "fmi2DoStep", ctypes.c_double(k * TS), ctypes.c_double(TS), ctypes.c_int(1)))
    warnings = [m for st, cat, m in c.s.rec.messages if st == 1]
    assert statuses == [1, 0, 0], statuses  # fmi2Warning once, then fmi2OK
    assert len(warnings) == 1 and "σ_min" in warnings[0] and "q̂" in warnings[0], warnings
    assert np.isfinite(c.reals("i", 40)).all()
    c.close()
