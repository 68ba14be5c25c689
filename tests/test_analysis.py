"""The post-processing: the rigid-body band (`analysis.peak_below_band`), the part of a tracking
error below the paper's 100-1500 Hz deformation band, without the forward-backward filter's
edge transients; the layout of the plane fit's residual."""
import numpy as np

from dlpm_cosim import analysis

FS = 1e4


def test_peak_below_band_keeps_a_slow_error_and_drops_a_resonance_and_the_filter_edges():
    t = np.arange(0, 2.0, 1 / FS)
    slow = 100e-9 * np.sin(2 * np.pi * 1.0 * t)  # 100 nm at 1 Hz: rigid-body tracking
    resonance = 1e-6 * np.sin(2 * np.pi * 226.5 * t + 0.4)  # 1 um at mode 1, seen by the beams
    e = np.column_stack([slow + resonance, resonance])
    peak = analysis.peak_below_band(e, FS)
    assert abs(peak[0] - 100e-9) < 2e-9, peak
    assert peak[1] < 2e-9, peak
    # the edges it leaves out are where the resonance leaks through the zero-phase filter
    whole = np.max(np.abs(analysis.below_band(e, FS)), axis=0)
    assert whole[1] > 10 * peak[1], (whole, peak)


def test_the_residual_of_the_plane_fit_is_row_major_like_a_runs_table():
    # a reduction over time sums in another order on a column-major array (pairwise along the
    # contiguous axis): a transposed residual moved an identified resonance by 1e-14 and every
    # run driven there; the stepped sine and the capture metrics expect rows
    from dlpm_cosim.experiments import AUX_X, AUX_Y

    table = np.random.default_rng(3).standard_normal((2000, 40))
    d = analysis.remove_mean_and_plane(table[:, 5:30], AUX_X, AUX_Y)
    assert d.flags["C_CONTIGUOUS"]
