"""Open-loop physics of DLPMPlant.fmu through fmpy: hover, free fall to contact, and
the shape of a mode driven at its frequency on the 25 auxiliary beams.

The coupling the tests need is measured through the FMU itself: from a saved FMU state, one
step with 1 A on amplifier k gives column k of Gamma = [M^r; Phi_f^T M^M] in the outputs W and Ff
(they are the wrench and modal forces the held currents exerted during the step, evaluated at
the step's initial pose), and the state is restored. So the levitation currents below are the
minimum-norm solution (6) of the plant's own M^r at the initial pose.
"""
import math
import os
import pathlib
import re
import subprocess
import sys

import numpy as np
import pytest

from fmu_util import Slave

G = 9.80665
TS = 1e-4


def names(base, n):
    return [f"{base}[{k}]" for k in range(1, n + 1)]


class Plant:
    def __init__(self, dist_dir, **start):
        self.s = Slave(dist_dir / "DLPMPlant.fmu", "plant")
        start.setdefault("noise_lifm", 0.0)
        self.s.init(**start)
        vr = self.s.vr
        self.vr_i = [vr[n] for n in names("i", 40)]
        self.vr_sel = [vr[n] for n in names("sel", 40)]
        self.vr_q = [vr[n] for n in names("q", 6)]
        self.vr_w = [vr[n] for n in names("W", 6)]
        self.vr_ff = [vr[n] for n in names("Ff", 9)]
        self.vr_zaux = [vr[n] for n in names("zaux", 25)]
        self.vr_gap = vr["gap"]
        self.t = 0.0

    def step(self, currents, h=TS):
        self.s.fmu.setReal(self.vr_i, list(currents))
        status = self.s.fmu.doStep(currentCommunicationPoint=self.t, communicationStepSize=h)
        self.t += h
        return status

    def q(self):
        return np.array(self.s.fmu.getReal(self.vr_q))

    def gamma(self):
        """Columns [W; Ff] per ampere of the 40 amplifiers at the current state (15 x 40)."""
        fmu = self.s.fmu
        state = fmu.getFMUstate()
        t = self.t
        cols = []
        for k in range(40):
            i = np.zeros(40)
            i[k] = 1.0
            self.step(i)
            cols.append(fmu.getReal(self.vr_w) + fmu.getReal(self.vr_ff))
            fmu.setFMUstate(state)
            self.t = t
        fmu.freeFMUstate(state)
        return np.array(cols).T

    def close(self):
        self.s.close()


@pytest.fixture(scope="module")
def mass_kg(dlpm_json):
    return dlpm_json("modes")["rigid_body"]["mass_kg"]


def levitation_currents(gamma, mass_kg):
    mr = gamma[:6]
    w = np.array([0, 0, mass_kg * G, 0, 0, 0])
    return mr.T @ np.linalg.solve(mr @ mr.T, w)


def test_with_minimum_norm_levitation_currents_the_plate_hovers(dist_dir, mass_kg):
    p = Plant(dist_dir)
    try:
        gamma = p.gamma()
        i = levitation_currents(gamma, mass_kg)
        print(f"levitation currents: peak {np.abs(i).max():.3f} A")
        assert np.abs(i).max() < 10.0
        q0 = p.q()
        n = 200
        for _ in range(n):
            p.step(i)
        t = n * TS
        acc = 2 * (p.q() - q0) / t**2
        print(f"accelerations after {t} s: {acc}")
        assert abs(acc[2]) < 1e-3
        assert np.all(np.abs(acc[:3]) < 1e-3) and np.all(np.abs(acc[3:]) < 1e-2)
    finally:
        p.close()


def test_with_zero_currents_the_plate_falls_with_g_and_contact_is_an_error_at_the_free_fall_time(dist_dir):
    p = Plant(dist_dir)
    try:
        gap0 = p.s.fmu.getReal([p.vr_gap])[0]
        expected = math.sqrt(2 * gap0 / G)
        from fmpy.fmi1 import FMICallException

        zeros = np.zeros(40)
        with pytest.raises(FMICallException):
            for _ in range(1000):
                p.step(zeros)
        msgs = [m for (st, cat, m) in p.s.rec.messages if "contact" in m]
        assert msgs, p.s.rec.messages[-3:]
        at = float(re.search(r"at t = ([0-9.eE+-]+) s", msgs[-1]).group(1))
        print(f"{msgs[-1]}\nexpected free-fall time {expected:.6f} s")
        assert abs(at - expected) < 0.01 * expected
        assert "pose" in msgs[-1]
    finally:
        p.close()


def _remove_mean_and_plane(values, x, y):
    a = np.column_stack([np.ones_like(x), x, y])
    coef, *_ = np.linalg.lstsq(a, values, rcond=None)
    return values - a @ coef


@pytest.mark.parametrize("mode", [1, 2])
def test_a_sinusoidal_current_at_a_modes_frequency_shows_that_modes_shape_on_the_aux_grid(
    dist_dir, dlpm_json, mass_kg, mode
):
    modes = dlpm_json("modes")["modes"]
    f = modes[mode - 1]["frequency_hz"]
    shape = np.array(modes[mode - 1]["w_at_aux"])
    p = Plant(dist_dir)
    try:
        gamma = p.gamma()
        i_lev = levitation_currents(gamma, mass_kg)
        coil = int(np.argmax(np.abs(gamma[6 + mode - 1])))  # highest coupling to the mode
        n = 1500
        z = np.empty((n, 25))
        tt = np.empty(n)
        for k in range(n):
            i = i_lev.copy()
            i[coil] += 0.3 * math.sin(2 * math.pi * f * p.t)
            p.step(i)
            tt[k] = p.t
            z[k] = p.s.fmu.getReal(p.vr_zaux)
        # complex amplitude at f over the last 1000 samples (lock-in), per beam
        sl = slice(n - 1000, n)
        ph = np.exp(-2j * math.pi * f * tt[sl])
        amp = (z[sl] - z[sl].mean(axis=0)).T @ ph
        xs = np.tile([-0.1, -0.05, 0.0, 0.05, 0.1], 5)
        ys = np.repeat([-0.1, -0.05, 0.0, 0.05, 0.1], 5)
        a = _remove_mean_and_plane(amp, xs, ys)
        w = _remove_mean_and_plane(shape, xs, ys)
        # the best complex scale of the shape; the correlation of the in-phase parts
        c = (np.vdot(w, a) / np.vdot(w, w))
        a_real = (a / (c / abs(c))).real
        corr = np.dot(a_real, w) / (np.linalg.norm(a_real) * np.linalg.norm(w))
        print(f"mode {mode} ({f:.1f} Hz), amplifier {coil + 1}: correlation {corr:.4f}")
        assert corr > 0.9
    finally:
        p.close()


def test_bad_config_keys_and_values_are_errors_naming_the_key(dist_dir, tmp_path):
    from fmpy.fmi1 import FMICallException

    for text, needle in [
        ('{"realism": {"amplifier_bandwidth_hz": -1}}', "amplifier_bandwidth_hz"),
        ('{"realism": {"multiplexer_dead_time_s": -1e-3}}', "multiplexer_dead_time_s"),
        ('{"realism": {"frame_suspension": {"frequency_hz": [0, 1, 1, 1]}}}', "frame_suspension.frequency_hz"),
        ('{"realism": {"frame_suspension": {"amplitude": 1e-6}}}', "amplitude"),
        ('{"no_such_key": 1}', "no_such_key"),
        ('{"seed": "seven"}', "string"),
    ]:
        cfg = tmp_path / "plant.json"
        cfg.write_text(text)
        s = Slave(dist_dir / "DLPMPlant.fmu", "plant")
        try:
            s.fmu.setupExperiment(startTime=0.0)
            s.set("config", str(cfg))
            s.fmu.enterInitializationMode()
            with pytest.raises(FMICallException):
                s.fmu.exitInitializationMode()
            assert any(needle in m for (_, _, m) in s.rec.messages), (needle, s.rec.messages)
        finally:
            s.fmu.freeInstance()


def _progress_of_a_fresh_plant(dist_dir, cache_dir, init_args=""):
    """The plant's logProgress lines when initialised (`Slave.init(init_args)`) in a fresh
    process (instances of one process share tables) with `cache_dir` as the table cache."""
    script = f"""
import sys
sys.path.insert(0, {str(pathlib.Path(__file__).parent)!r})
from fmu_util import Slave
s = Slave({str(dist_dir / "DLPMPlant.fmu")!r}, "plant")
s.fmu.setDebugLogging(True, [])
s.init({init_args})
for _, cat, m in s.rec.messages:
    if cat == "logProgress":
        print(m)
"""
    env = dict(os.environ, DLPM_CACHE_DIR=str(cache_dir))
    out = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True, timeout=600)
    print(out.stdout, out.stderr)
    assert out.returncode == 0
    return out.stdout


def test_at_its_defaults_the_plant_uses_the_tables_shipped_in_its_fmu(dist_dir, tmp_path):
    # with an empty cache directory: the nominal plant must neither read nor build anything there
    out = _progress_of_a_fresh_plant(dist_dir, tmp_path / "empty-cache")
    assert "coupling tables loaded from" in out and "resources" in out
    assert "building" not in out
    assert not (tmp_path / "empty-cache").exists() or not any((tmp_path / "empty-cache").iterdir())


def test_realism_scale_out_of_range_is_refused_and_beyond_the_plate_an_error_naming_the_key(dist_dir):
    from fmpy.fmi1 import FMICallException

    s = Slave(dist_dir / "DLPMPlant.fmu", "plant")
    try:
        s.fmu.setupExperiment(startTime=0.0)
        for bad, needle in [(-1.0, "below its minimum 0"), (float("nan"), "realism_scale"), (1e3, "above its maximum")]:
            s.rec.clear()
            with pytest.raises(FMICallException):
                s.set("realism_scale", bad)
            assert any(needle in m for (_, _, m) in s.rec.messages), (bad, s.rec.messages)
        # 40 x the typical 3 % modulus error: no plate left; refused at initialisation, by name
        s.set("realism", True)
        s.set("realism_scale", 40.0)
        s.fmu.enterInitializationMode()
        s.rec.clear()
        with pytest.raises(FMICallException):
            s.fmu.exitInitializationMode()
        assert any("modulus_factor" in m for (_, _, m) in s.rec.messages), s.rec.messages
    finally:
        s.fmu.freeInstance()


def test_realism_at_scale_zero_is_the_nominal_plant_with_its_shipped_tables(dist_dir, tmp_path):
    # the same key as the nominal plant's: the shipped tables, nothing built, in a fresh process
    out = _progress_of_a_fresh_plant(dist_dir, tmp_path / "empty-cache", "realism=True, realism_scale=0.0")
    assert "coupling tables loaded from" in out and "resources" in out
    assert "building" not in out
