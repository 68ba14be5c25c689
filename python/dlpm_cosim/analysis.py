"""Post-processing of the 25 auxiliary z interferometers, exactly as the paper's Section IV-B:
per instant subtract the mean of the 25 signals, subtract a fitted plane (removes the rigid-body
rotations), band-pass 100-1500 Hz, then the l2 measure e_l2 of eq. (14); the relative reduction
of eq. (15) subtracts the Exp. 1 level (noise and inherent disturbances) from Exp. 2 and 3.

The paper does not state the band-pass filter's type or order; here it is a 4th-order Butterworth
band-pass applied forward and backward (zero phase, so a phase shift cannot move energy between
experiments), as second-order sections.
"""
import functools

import numpy as np

BAND_HZ = (100.0, 1500.0)


def remove_mean_and_plane(z, x, y):
    """z: (N, 25) samples of the beams at positions x, y (25 each, m). Returns the residual
    after a least-squares fit of a + b x + c y per instant (mean and plane in one fit: the mean
    removal of the paper is the a term; with it the fit of the plane is the same)."""
    a = np.column_stack([np.ones_like(x), x, y])
    coef, *_ = np.linalg.lstsq(a, np.asarray(z).T, rcond=None)
    return np.asarray(z) - (a @ coef).T


def _butter_sos(order, band, btype, fs):
    """The filter's second-order sections, designed once per process (a copy each call:
    sosfilt wants a writable array)."""
    return _butter_sos_cached(order, band, btype, fs).copy()


@functools.lru_cache(maxsize=None)
def _butter_sos_cached(order, band, btype, fs):
    from scipy import signal  # here: its import costs ~1 s of CPU, which a process that only tabulates saves

    return signal.butter(order, band, btype=btype, fs=fs, output="sos")


def band_pass(z, fs, band=BAND_HZ, order=4):
    from scipy import signal

    return signal.sosfiltfilt(_butter_sos(order, tuple(band), "bandpass", fs), z, axis=0)


def below_band(e, fs, order=4):
    """The part of signals e (N, k) below the deformation band (low-pass at its 100 Hz edge,
    Butterworth forward and backward): of a tracking error q̂ - r, the rigid-body motion
    without the flexible modes that the interferometers see at their beam points."""
    from scipy import signal

    return signal.sosfiltfilt(_butter_sos(order, BAND_HZ[0], "lowpass", fs), e, axis=0)


EDGE_S = 0.05


def peak_below_band(e, fs, edge_s=EDGE_S):
    """Per column the peak |below_band(e)| without the first and last `edge_s` seconds: there
    the forward-backward filter starts from its padding, and a resonance in e leaves a
    transient (measured: a 1 um oscillation at 226.5 Hz gave 0.73 um in the first samples,
    0.27 um from 20 ms on; the 100 Hz filter's impulse response has decayed by then)."""
    n = int(round(edge_s * fs))
    low = below_band(e, fs)
    if low.shape[0] <= 2 * n:
        raise ValueError(f"peak_below_band: {low.shape[0]} samples, need more than 2 x {n} (edge_s = {edge_s} s)")
    return np.max(np.abs(low[n : low.shape[0] - n]), axis=0)


def deformation(z, x, y, fs):
    """The processed deformation signals (N, 25): mean and plane removed, band-passed."""
    return band_pass(remove_mean_and_plane(z, x, y), fs)


def e_l2(z, x, y, fs):
    """Eq. (14): sqrt(sum_i ||y_i||^2 / (25 N)) of the processed signals, in the unit of z."""
    return e_l2_of(deformation(z, x, y, fs))


def e_l2_of(d):
    """Eq. (14) of signals already processed by `deformation`."""
    n, m = d.shape
    return float(np.sqrt(np.sum(d**2) / (m * n)))


def relative_reduction_pct(e1, e2, e3):
    """Eq. (15): |(e2 - e3) / (e2 - e1)| * 100 %."""
    return float(abs((e2 - e3) / (e2 - e1)) * 100.0)


def static_deformation(z, x, y):
    """RMS over the 25 beams of the time-averaged deformation (mean and plane removed, NOT
    band-passed): the quasi-static bending that eq. (14)'s 100-1500 Hz band leaves out, e.g. the
    levitation currents' bending under rigid-body commutation at standstill."""
    return static_deformation_of(remove_mean_and_plane(z, x, y))


def static_deformation_of(residual):
    """`static_deformation` of signals whose mean and plane `remove_mean_and_plane` removed."""
    return float(np.sqrt(np.mean(np.mean(residual, axis=0) ** 2)))


def worst_case_map(z, x, y, fs):
    """Per beam the largest |deformation| over the run (what Figs. 6 and 7 plot)."""
    return worst_case_map_of(deformation(z, x, y, fs))


def worst_case_map_of(d):
    """`worst_case_map` of signals already processed by `deformation`."""
    return np.max(np.abs(d), axis=0)


def frequency_response(z, x, y, drive, t, freq_hz):
    """One point of a stepped-sine measurement: the complex response of the 25 beams (z: (N, 25),
    m, at x, y) per unit of the drive (N samples, A) at `freq_hz`, each demodulated at that
    frequency over the whole periods the samples (times t, s) hold, after the mean and plane are
    removed per instant (the rigid-body motion out). Returns 25 complex values (m/A)."""
    t = np.asarray(t, dtype=float)
    n = int(np.floor((t[-1] - t[0]) * freq_hz) / freq_hz / (t[1] - t[0]))  # whole periods
    if n < 2:
        raise ValueError(f"frequency_response: {t[-1] - t[0]:.4g} s hold no whole period of {freq_hz} Hz")
    e = np.exp(-2j * np.pi * freq_hz * t[:n])
    d = remove_mean_and_plane(np.asarray(z)[:n], x, y)
    return (d * e[:, None]).mean(axis=0) / (np.asarray(drive)[:n] * e).mean()


def fit_resonance(freqs_hz, responses):
    """The natural frequency and damping of one mode from a stepped sine around it: `responses`
    (len(freqs_hz), k) the complex responses of k sensors (`frequency_response`). They are
    projected on the spatial pattern of the strongest point, h(f), and fitted with one mode,
    h = c / (f_n² - f² + 2jζ f_n f), c complex (the sensors' shape and the phase), f_n and ζ real:
    nonlinear least squares on h/h_model - 1, from f_n at the largest |h| and ζ = 0.01 (a
    polynomial fit of 1/h with f_n² free to be complex is ill-conditioned over a band of a few
    percent). Returns {"frequency_hz", "damping_ratio", "rms_misfit"} (misfit relative to |h|)."""
    from scipy.optimize import least_squares

    f = np.asarray(freqs_hz, dtype=float)
    r = np.asarray(responses, dtype=complex)
    if r.ndim == 1:
        r = r[:, None]
    if len(f) < 3:
        raise ValueError(f"fit_resonance: {len(f)} frequencies, need at least 3")
    k = int(np.argmax(np.linalg.norm(r, axis=1)))
    v = r[k] / np.linalg.norm(r[k])
    h = r @ v.conj()

    def shape(fn, zeta):
        return 1.0 / (fn**2 - f**2 + 2j * zeta * fn * f)

    def c_of(fn, zeta):  # the best complex scale for given f_n, ζ (linear)
        s = shape(fn, zeta)
        return np.vdot(s, h) / np.vdot(s, s)

    def misfit(p):
        fn, zeta = p
        m = c_of(fn, zeta) * shape(fn, zeta)
        q = h / m - 1.0
        return np.concatenate([q.real, q.imag])

    sol = least_squares(misfit, x0=[f[k], 0.01], bounds=([f.min() * 0.5, 1e-5], [f.max() * 2.0, 0.5]),
                        x_scale=[f[k] * 1e-3, 1e-3], xtol=1e-12, ftol=1e-12)
    fn, zeta = sol.x
    return {"frequency_hz": float(fn), "damping_ratio": float(zeta),
            "rms_misfit": float(np.sqrt(np.mean(sol.fun**2) * 2))}
