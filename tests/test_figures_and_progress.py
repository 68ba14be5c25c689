"""What `cargo xtask reproduce` prints and draws, on made-up results (no runs): the maps' fill
stays within the beams' values (no negative worst-case deformation), the figures draw with
their notes, and a learning trial's label says when it is the error before learning."""
import numpy as np
import pytest

from dlpm_cosim import experiments

CHOICES = {1: {"x_m": 0.0, "y_m": -0.02, "frequency_hz": 226.5, "amplifier": 11},
           2: {"x_m": 0.025, "y_m": -0.025, "frequency_hz": 546.5, "amplifier": 30}}


def sharp_map(peak):
    # a corner-heavy map like mode 1's: a cubic fill undershoots below zero next to the peaks
    v = np.zeros(25)
    v[[0, 4, 20, 24]] = peak
    v[[2, 10, 14, 22]] = 0.0
    return v


def test_the_filled_map_never_leaves_the_range_of_the_beams_values():
    for values in (sharp_map(6000.0), np.random.default_rng(3).uniform(0, 30, 25)):
        _, _, filled = experiments.filled_map(values)
        assert filled.min() >= values.min() and filled.max() <= values.max() + 1e-9
        # the beams themselves are kept exactly (the 81-point grid has them at every 10th point)
        assert np.allclose(filled[::20, ::20].ravel(), values)


@pytest.mark.parametrize("kind", ["standstill", "motion"])
@pytest.mark.parametrize("shared", [False, True])
def test_the_figures_draw_from_results(tmp_path, kind, shared):
    t = np.arange(2.5, 8.5, 1e-3)
    results = {}
    for m in (1, 2):
        for exp, peak in (("exp2", 6000.0), ("exp3", 150.0)):
            results[f"{kind}_mode{m}_{exp}"] = {"worst_map_nm": sharp_map(peak).tolist()}
    results[f"{kind}_mode1_exp1"] = {"t": t.tolist(), "r_x": np.clip((t - 3.5) * 0.05, 0, 0.1).tolist()}
    experiments.figure(kind, CHOICES, results, tmp_path, shared_scale=shared)
    name = {"standstill": "fig6_standstill.png", "motion": "fig7_motion.png"}[kind]
    assert (tmp_path / name).stat().st_size > 50_000


def test_learning_trials_are_labelled_and_the_first_is_the_error_before_learning():
    labels = experiments.trial_labels(3)
    assert labels[0] == "trial 1, before learning (the paper's controller)"
    assert labels[1:] == ["trial 2, learned from trial 1", "trial 3, learned from trials 1-2"]
    t = {"settings": {"learn_trials": 1}, "tracking": {},
         "learning": {"learn_motion_mode1_exp1": {"trials": [{"peak_error": [12.5e-6, 1e-6, 2e-6], "cpu_s": 1.7}]}}}
    text = experiments.format_tracking(t)
    assert "before learning" in text and "12500.0" in text


def test_the_tracking_report_gives_all_six_dofs():
    e = [1e-9, 2e-9, 3e-9, 4e-9, 5e-9, 6e-9]
    t = {"settings": {}, "tracking": {"standstill_mode1_exp1": {
        "rms_qhat_minus_r": e, "peak_qhat_minus_r": [2 * v for v in e]}}}
    text = experiments.format_tracking(t)
    rows = [line for line in text.splitlines() if line.strip().startswith("standstill_mode1_exp1")]
    assert len(rows) == 2, text  # translations [nm], then rotations [nrad]
    assert "1.00 / 2.00 / 3.00" in rows[0] and "4.0 / 5.0 / 6.0" in rows[1] and "8.0 / 10.0 / 12.0" in rows[1], text


def test_the_tracking_report_gives_the_true_pose_and_the_plate_edge():
    e = [1e-9, 2e-9, 3e-9, 4e-9, 5e-9, 6e-9]
    t = {"settings": {}, "tracking": {"standstill_mode1_exp1": {
        "rms_qhat_minus_r": e, "peak_qhat_minus_r": [2 * v for v in e],
        "rms_true_minus_r": [10 * v for v in e], "peak_true_minus_r": [20 * v for v in e],
        "edge_peak_qhat_minus_r": [7e-9, 8e-9, 9e-9], "edge_peak_true_minus_r": [70e-9, 80e-9, 90e-9]}}}
    text = experiments.format_tracking(t)
    rows = [line for line in text.splitlines() if line.strip().startswith("standstill_mode1_exp1")]
    assert len(rows) == 3, text  # translations, rotations, the edge
    assert "20.0 / 40.0 / 60.0" in rows[0], text  # the true peak of x, y, z
    assert "40.0 / 50.0 / 60.0" in rows[1] and "80.0 / 100.0 / 120.0" in rows[1], text  # true rotations
    assert "7.0 / 8.0 / 9.0" in rows[2] and "70.0 / 80.0 / 90.0" in rows[2], text


def test_the_edge_peak_equals_the_peak_of_the_edge_error_bit_for_bit():
    rng = np.random.default_rng(7)
    corners = [[0.1625, 0.175, 0.01], [-0.1625, 0.175, 0.01], [0.1625, -0.175, 0.01], [-0.1625, -0.175, 0.01]]
    # a strided view, as a run's columns are
    table = rng.standard_normal((5000, 20)) * np.array([1e-8] * 3 + [1e-7] * 3 + [1.0] * 14)
    err = table[:, :6]
    want = np.max(np.abs(experiments.edge_error(err, corners)), axis=(0, 1))
    got = experiments.edge_peak(err, corners)
    assert got.tobytes() == want.tobytes(), (got, want)
    err = err.copy()
    err[17, 4] = np.nan
    assert np.isnan(experiments.edge_peak(err, corners)[[0, 2]]).all()


def test_the_edge_error_is_the_rigid_motion_of_the_corners():
    corners = [[0.1625, 0.175, 0.01], [-0.1625, -0.175, 0.01]]
    # 1 nm along x, then 1 µrad about z: a corner at (x, y) moves by (-y, x) µm per µrad; 2 µrad
    # about x lifts the +y corner by y·2 µrad and moves it along y by -z·2 µrad
    err = np.array([[1e-9, 0, 0, 0, 0, 1e-6], [0, 0, 0, 2e-6, 0, 0]])
    d = experiments.edge_error(err, corners)
    assert d.shape == (2, 2, 3)
    np.testing.assert_allclose(d[0, 0], [1e-9 - 0.175e-6, 0.1625e-6, 0.0], atol=1e-18)
    np.testing.assert_allclose(d[0, 1], [1e-9 + 0.175e-6, -0.1625e-6, 0.0], atol=1e-18)
    np.testing.assert_allclose(d[1, 0], [0.0, -0.01 * 2e-6, 0.175 * 2e-6], atol=1e-18)
