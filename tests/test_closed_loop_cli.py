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
