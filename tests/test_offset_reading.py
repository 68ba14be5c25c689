"""The eddy-current reading of the metrology offset through the FMUs (docs/design.md §3.5, §4.1,
§5.5): the plant's `offset_meas`, and the controller commutating with it (connected, the
master's default) or at q̂ in the metrology frame (not connected: its input held at 0).

The measure of the commutation pose is the wrench error the plate feels, W − Wpred: the true
wrench of the applied currents (the plant's W) against what the controller's nominal Γ̂ at its
commutation pose predicted for them (Wpred). With the realism's offset unseen, Γ̂ is evaluated
0.14 mm and 50 µrad away from where the plate is in the stator frame."""
import numpy as np
import pytest
from fmpy import read_model_description

from dlpm_cosim import master

# Realism::typical's offset: the pose of M in C, [d_x d_y d_z χ ψ γ] (m, rad)
OFFSET = np.array([100e-6, 100e-6, 20e-6, 0.0, 0.0, 50e-6])
# OffsetSensor::default: noise RMS and resolution per translation / rotation
NOISE, LSB = (1e-6, 2e-6), (2e-6, 2e-6)
T_END = 0.3
FROM = 0.1  # past the start, where the integrators take up the offset


@pytest.fixture(scope="module")
def runs(dist_dir):
    # The plate starts where the controller holds it, r = (0, -20 mm) at the nominal gap in the
    # metrology frame: in the stator frame R_z(50 urad) r + d (the realism's offset).
    md = read_model_description(str(dist_dir / "DLPMPlant.fmu"))
    z_nominal = float(next(v.start for v in md.modelVariables if v.name == "z0"))
    plant = {"realism": True, "x0": 50e-6 * 0.02 + 100e-6, "y0": -0.02 + 100e-6, "z0": z_nominal + 20e-6}
    ctrl = {"y_ref": -0.02}
    return {on: master.run(dist_dir, T_END, plant_params=plant, controller_params=ctrl, offset_reading=on)
            for on in (True, False)}


def wrench_error(r):
    """|W − Wpred| per step from FROM on: the plant's W at row k + 1 is the wrench of the currents
    the controller output at row k (Jacobi), whose prediction is Wpred at row k."""
    k0 = int(round(FROM / 1e-4))
    return np.abs(r["W"][k0 + 1:] - r["Wpred"][k0:-1])


def test_the_plant_reads_the_offset_on_its_grid_with_the_stated_noise(runs):
    o = runs[True]["offset_meas"]
    n = len(o)
    for k in range(6):
        sigma, lsb = NOISE[k >= 3], LSB[k >= 3]
        steps = o[:, k] / lsb
        np.testing.assert_allclose(steps, np.round(steps), atol=1e-6)
        sd = np.sqrt(sigma**2 + lsb**2 / 12)
        assert o[:, k].std() == pytest.approx(sd, rel=0.05), k
        assert abs(o[:, k].mean() - OFFSET[k]) < 5 * sd / np.sqrt(n) + 0.02 * lsb, (k, o[:, k].mean())
    # a noise stream of its own: the same readings whether the controller takes them or not,
    # and the interferometers' noise does not depend on it
    np.testing.assert_array_equal(runs[True]["offset_meas"], runs[False]["offset_meas"])
    np.testing.assert_array_equal(runs[True]["y"][0], runs[False]["y"][0])


def test_connected_the_commutation_is_at_the_plates_stator_pose(runs):
    on, off = (wrench_error(runs[c]).max(axis=0) for c in (True, False))
    print(f"peak |W - Wpred| from {FROM} s, connected: {np.array2string(on, precision=4)}; "
          f"not connected: {np.array2string(off, precision=4)} (N, N.m)")
    # without the reading the offset dominates the force error; with it, the magnet scatter is left
    assert np.linalg.norm(off[:3]) > 0.2
    assert np.linalg.norm(on[:3]) < 0.5 * np.linalg.norm(off[:3])
    # qm is the true pose in the metrology frame: q = R_z(γ) qm + d, exactly the offset's map
    for r in runs.values():
        q, qm = r["q"], r["qm"]
        c, s_ = np.cos(OFFSET[5]), np.sin(OFFSET[5])
        np.testing.assert_allclose(q[:, 0], c * qm[:, 0] - s_ * qm[:, 1] + OFFSET[0], atol=1e-15)
        np.testing.assert_allclose(q[:, 1], s_ * qm[:, 0] + c * qm[:, 1] + OFFSET[1], atol=1e-15)
        np.testing.assert_allclose(q[:, 2], qm[:, 2] + OFFSET[2], atol=1e-15)
        np.testing.assert_allclose(q[:, 5], qm[:, 5] + OFFSET[5], atol=1e-15)
    # the start from rest on the feedforward alone sets the plate moving by µm, more with the
    # commutation's force error when the offset is unread; both settle toward r in the metrology
    # frame (the feedback's), the connected one faster: over the run's last 20 ms
    k0 = int(round((T_END - 0.02) / 1e-4))
    err = {on: np.abs(r["qm"][k0:, :3] - r["r"][k0:, :3]).max() for on, r in runs.items()}
    print(f"peak |qm - r| over the last 20 ms: connected {err[True] * 1e9:.1f} nm, not {err[False] * 1e9:.1f} nm")
    assert err[True] < 0.5 * err[False]
