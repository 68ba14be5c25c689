"""`dlpm closed-loop` (plant + controller in-process, no FMI) against the same scenario through
both FMUs and the Python master (fmpy's FMU2Slave): with the master's Jacobi order and one
sample of delay they must agree bit for bit, realism on. That ties every number the in-process
runner gives (docs, investigations) to the FMUs people import."""
import json
import subprocess

import numpy as np

from dlpm_cosim import master

X, Y, T = 0.0, -0.02, 0.1


def test_in_process_loop_is_bit_identical_to_the_fmus_through_fmpy(dlpm_bin, dist_dir, tmp_path):
    trace = tmp_path / "cl.csv"
    out = subprocess.run(
        [str(dlpm_bin), "closed-loop", "--x", str(X), "--y", str(Y), "--realism", "--duration", str(T),
         "--from", "0", "--trace", str(trace), "--json"],
        check=True, capture_output=True, text=True,
    )
    summary = json.loads(out.stdout)
    assert summary["error"] is None
    d = np.loadtxt(trace, delimiter=",")
    r = master.run(dist_dir, T, plant_params=dict(x0=X, y0=Y, realism=True, seed=1),
                   controller_params=dict(x_ref=X, y_ref=Y))
    assert r.error is None
    # master row k+1 holds the controller's sample at t_k (its outputs appear one step later)
    n = len(d)
    assert n == int(round(T / 1e-4)) and len(r.t) == n + 1
    e_fmu = r["qhat"][1 : n + 1] - r["r"][1 : n + 1]
    np.testing.assert_array_equal(d[:, 1:7], e_fmu)
    # and the plant's true pose at t_k (row k of the master) minus the same reference
    np.testing.assert_array_equal(d[:, 7:13], r["q"][:n] - r["r"][1 : n + 1])
    assert np.abs(d[:, 1:4]).max() > 1e-6  # it did something (the 0.1 mm offset transient)


def test_a_learned_feedforward_file_acts_the_same_in_process_and_in_the_controller_fmu(dlpm_bin, dist_dir, tmp_path):
    """`dlpm ilc --out F` writes a controller config file; given to the controller FMU's `config`
    parameter it must act exactly as in the in-process loop (`closed-loop --controller-file F`),
    and it must act at all (the currents differ from the same run without it)."""
    ff = tmp_path / "learned.json"
    x0, y0, move = -0.05, -0.02, {"traj_dx": 0.002}
    subprocess.run(
        [str(dlpm_bin), "ilc", "--x", str(x0), "--y", str(y0), "--realism", "--controller", json.dumps(move),
         "--trials", "1", "--settle", "0.05", "--lead-in", "0.01", "--window", "0.15", "--tail-hold", "0.02", "--no-check", "--out", str(ff)],
        check=True, capture_output=True, text=True,
    )
    t_move, duration = 0.03, 0.2
    trace = tmp_path / "cl.csv"
    ctrl = dict(move, t_move=t_move)
    subprocess.run(
        [str(dlpm_bin), "closed-loop", "--x", str(x0), "--y", str(y0), "--realism", "--duration", str(duration),
         "--from", "0", "--controller", json.dumps(ctrl), "--controller-file", str(ff), "--trace", str(trace)],
        check=True, capture_output=True, text=True,
    )
    d = np.loadtxt(trace, delimiter=",")
    params = dict(x_ref=x0, y_ref=y0, **ctrl)
    plant = dict(x0=x0, y0=y0, realism=True, seed=1)
    r = master.run(dist_dir, duration, plant_params=plant, controller_params=dict(params, config=str(ff)))
    plain = master.run(dist_dir, duration, plant_params=plant, controller_params=params)
    assert r.error is None and plain.error is None
    n = len(d)
    np.testing.assert_array_equal(d[:, 1:7], r["qhat"][1 : n + 1] - r["r"][1 : n + 1])
    assert np.abs(r["i"] - plain["i"]).max() > 1e-4  # A: the learned wrench is there


def test_the_summary_names_its_window_and_separates_the_transient_and_the_metrology_offset(dlpm_bin):
    # the README's example: realism on, so the plate starts 0.1 mm from where it is held
    args = [str(dlpm_bin), "closed-loop", "--x", "0", "--y", "-0.02", "--realism", "--duration", "2.6"]
    s = json.loads(subprocess.run(args + ["--json"], check=True, capture_output=True, text=True).stdout)
    assert s["settled_from_s"] == 2.5 and s["settled_samples"] == 1000
    # the window's peak is the transient at its start; settled, the tracking is at the noise
    # (the offset reading connected: without it the start is 1.2 um in x, with it 73 nm)
    assert s["peak_x_time_s"] == 0.5 and s["peak_error"][0] > 20 * s["settled_peak_error"][0]
    # settled: the noise, and the offset reading's noise through the commutation (1.2 nm RMS in z)
    assert max(s["settled_peak_error"][:3]) < 5e-9 and max(s["settled_rms_error"][:3]) < 2e-9
    # q - r is the realism's metrology offset (100, 100, 20 um; 50 urad about z) plus what is left
    offset = np.array([100e-6, 100e-6, 20e-6])
    assert np.all(np.abs(np.array(s["mean_true_error"][:3]) - offset) < 2e-6), s["mean_true_error"]
    assert abs(s["mean_true_error"][5] - 50e-6) < 1e-6
    assert np.all(np.array(s["rms_true_error_about_mean"][:3]) < 0.05 * np.array(s["rms_true_error"][:3]))
    text = subprocess.run(args, check=True, capture_output=True, text=True).stdout
    print(text)
    assert "statistics over the window 0.500–2.600 s" in text
    assert "settled, from 2.500 s" in text and "start-up transient" in text and "metrology offset" in text
