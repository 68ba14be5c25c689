"""The resonance the experiments drive at: a stepped sine through the FMUs (Exp. 2's setup, the
disturbance amplifier at each frequency in turn, the auxiliary beams demodulated), fitted with
one mode (`analysis.fit_resonance`), against the plant's own modal frequency (`dlpm modes
--realism`: the plate the plant builds with its realism on)."""
import numpy as np
import pytest

from dlpm_cosim import analysis, experiments


def test_the_fit_recovers_a_mode_from_complex_responses_of_several_sensors():
    f = 500.0 * (1 + np.array([-0.03, -0.02, -0.01, 0.0, 0.01]))
    fn, zeta = 489.3, 0.012
    shape = np.array([1.0, -0.4 + 0.1j, 0.25])  # sensor pattern and an arbitrary phase
    h = (2.0 - 1.5j) / (fn**2 - f**2 + 2j * zeta * fn * f)
    rng = np.random.default_rng(3)
    responses = h[:, None] * shape[None, :] * (1 + 1e-3 * rng.standard_normal((5, 3)))
    fit = analysis.fit_resonance(f, responses)
    assert fit["frequency_hz"] == pytest.approx(fn, rel=2e-4)
    assert fit["damping_ratio"] == pytest.approx(zeta, rel=0.05)
    assert fit["rms_misfit"] < 5e-3
    with pytest.raises(ValueError, match="at least 3"):
        analysis.fit_resonance(f[:2], responses[:2])


def test_the_stepped_sine_finds_the_plants_resonance_within_0_2_percent(dist_dir, dlpm_json, dlpm_bin):
    plant_hz = dlpm_json("modes", "--realism")["modes"][0]["frequency_hz"]
    choice = experiments.modal_choice(dlpm_bin)[1]
    fit = experiments.identify_resonance(dist_dir, choice, realism=True)
    print(f"model {choice['frequency_hz']:.3f} Hz, plant {plant_hz:.4f} Hz, identified {fit['frequency_hz']:.4f} Hz, "
          f"zeta {fit['damping_ratio']:.5f}, misfit {fit['rms_misfit']:.2e}; points {fit['points']}")
    # the realism lowers the mode by ~2 %: driving at the model's frequency is off resonance
    assert plant_hz < 0.99 * choice["frequency_hz"]
    assert fit["frequency_hz"] == pytest.approx(plant_hz, rel=2e-3)
    assert fit["damping_ratio"] == pytest.approx(0.01, rel=0.05)  # the plant's DEFAULT_DAMPING_RATIO


def test_the_tables_carry_the_identified_frequency_beside_the_models():
    choices = {1: {"x_m": 0.0, "y_m": -0.02, "amplifier": 11, "frequency_hz": 226.5}}
    results = {f"standstill_mode1_{e}": {"e_l2_nm": v} for e, v in (("exp1", 0.1), ("exp2", 100.0), ("exp3", 2.0))}
    results["ident_mode1"] = {"frequency_hz": 222.1, "damping_ratio": 0.01}
    row = experiments.tables(choices, results)["standstill"]["mode1"]
    assert row["frequency_hz"] == 226.5 and row["identified_frequency_hz"] == 222.1
    assert "mode 1 222.10 Hz (226.50, -1.94 %)" in experiments.format_tables(experiments.tables(choices, results))
