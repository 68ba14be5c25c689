"""`dlpm coupling --modal-choice`: the experiments' disturbance amplifier per mode, strong and
selective. The selectivity bound (`--max-leak`) is a model prediction of how much the modes the
controller does not control answer in Exp. 3 (the overactuation feedforward's compensating
currents included) relative to the driven mode in Exp. 2; here it is checked against the
in-process closed loop (`dlpm closed-loop`, realism off), whose modal coordinates seen on the
auxiliary beams give the same ratio as measured.
"""
import json
import subprocess

import numpy as np
import pytest

from dlpm_cosim import experiments


@pytest.fixture(scope="module")
def choices(dlpm_json):
    strongest = {m["mode"]: m for m in dlpm_json("coupling", "--modal-choice", "--max-leak", "inf")["modes"]}
    selective = {m["mode"]: m for m in dlpm_json("coupling", "--modal-choice")["modes"]}
    return strongest, selective


@pytest.fixture(scope="module")
def w_at_aux(dlpm_json):
    return np.array([m["w_at_aux"] for m in dlpm_json("modes")["modes"]])  # n_f x 25


def measured_leak(dlpm_bin, tmp_path, w_at_aux, c):
    """Exp. 3 over Exp. 2 of the flexible deflection on the 25 beams (RMS over beams and time,
    mean removed), realism off, 0.3 s of steady state after 0.1 s (τ = 1/(ζω₄) = 15 ms)."""
    rms = []
    for ff in (False, True):
        ctrl = {"dist_amp": experiments.DIST_A, "dist_freq": c["frequency_hz"], "dist_coil": c["amplifier"],
                "ff_oa": ff, "commutation": 2, "nf_ctrl": 4}
        trace = tmp_path / f"mode{c['mode']}_amp{c['amplifier']}_{ff}.csv"
        subprocess.run([str(dlpm_bin), "closed-loop", "--x", str(c["x_m"]), "--y", str(c["y_m"]), "--duration", "0.4",
                        "--from", "0.1", "--controller", json.dumps(ctrl), "--trace", str(trace)],
                       check=True, capture_output=True, text=True)
        d = np.loadtxt(trace, delimiter=",")
        qf = d[1000:, 14:14 + w_at_aux.shape[0]]  # t, q̂ − r (6), q − r (6), switched, q_f
        z = (qf - qf.mean(axis=0)) @ w_at_aux
        rms.append(np.sqrt(np.mean(z**2)))
    return rms[1] / rms[0]


def test_every_controlled_mode_gets_a_selective_amplifier(choices):
    _, selective = choices
    for m in (1, 2, 3, 4):
        assert selective[m]["leak_ratio"] <= experiments.MAX_LEAK, selective[m]


def test_the_strongest_amplifier_for_mode_4_is_not_selective_and_modes_1_2_keep_theirs(choices):
    strongest, selective = choices
    assert strongest[4]["leak_ratio"] > experiments.MAX_LEAK, strongest[4]  # 0.080
    assert (selective[4]["x_m"], selective[4]["y_m"], selective[4]["amplifier"]) != (
        strongest[4]["x_m"], strongest[4]["y_m"], strongest[4]["amplifier"])
    for m in (1, 2):  # the paper's modes: already selective, so the same choice as before
        assert selective[m] == {**strongest[m], "leak_ratio": selective[m]["leak_ratio"]}


def test_the_predicted_leak_is_what_the_closed_loop_shows(choices, dlpm_bin, tmp_path, w_at_aux):
    strongest, selective = choices
    for c in (strongest[4], selective[4]):
        got = measured_leak(dlpm_bin, tmp_path, w_at_aux, c)
        print(f"amplifier {c['amplifier']} at ({c['x_m']}, {c['y_m']}) m: leak predicted {c['leak_ratio']:.3f}, "
              f"measured {got:.3f}")
        # the prediction uses the shapes at the plate's position, the measurement the centred
        # ones (`dlpm modes`), and neither the band-pass nor the plane removal of eq. (14);
        # measured 1.05 and 1.0 times the prediction
        assert 0.75 * c["leak_ratio"] < got < 1.33 * c["leak_ratio"], (c, got)
