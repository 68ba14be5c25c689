"""Independent check of the feedback design (docs/design.md §4, §7).

Builds each DOF's open loop from `dlpm controller --json` with python-control (PyPI): the
continuous controller (num/den, descending powers of s) times the rigid-body plant 1/(m s²),
and the discrete controller (product of the second-order sections at Ts) times the plant behind
a zero-order hold, with and without the one-sample computational delay. Checks: crossover at
the requested bandwidth within 3 %, phase margin >= 30 deg, closed loop stable.
"""
import math

import control as ct
import numpy as np
import pytest

BANDWIDTHS = [None, 14.0]  # None: the default (9.5 Hz)


@pytest.fixture(scope="module", params=BANDWIDTHS, ids=["default", "14Hz"])
def design(request, dlpm_json):
    args = ["controller"]
    if request.param is not None:
        args += ["--bandwidth", str(request.param)]
    out = dlpm_json(*args)
    fc = 9.5 if request.param is None else request.param
    assert out["bandwidth_hz"] == pytest.approx(fc)
    return fc, out


def rigid_plant(inertia):
    return ct.tf([1.0], [inertia, 0.0, 0.0])


def discrete_controller(dof, ts):
    c = ct.tf([1.0], [1.0], ts)
    for b0, b1, b2, a0, a1, a2 in dof["sos"]:
        c = c * ct.tf([b0, b1, b2], [a0, a1, a2], ts)
    return c


def crossover_hz(loop, ts=None, f_lo=0.1, f_hi=1000.0):
    """Lowest frequency where |L| falls through 1, by a dense grid then bisection."""

    def mag(f):
        s = np.exp(2j * math.pi * f * ts) if ts else 2j * math.pi * f
        return abs(complex(loop(s)))

    grid = np.geomspace(f_lo, f_hi, 1500)
    m = np.array([mag(f) for f in grid])
    idx = np.nonzero((m[:-1] >= 1.0) & (m[1:] < 1.0))[0]
    assert len(idx) >= 1, "no gain crossover found"
    lo, hi = grid[idx[0]], grid[idx[0] + 1]
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if mag(mid) >= 1.0 else (lo, mid)
    f = 0.5 * (lo + hi)
    s = np.exp(2j * math.pi * f * ts) if ts else 2j * math.pi * f
    pm = 180.0 + math.degrees(np.angle(complex(loop(s))))
    # A single crossover: |L| stays below 1 above it (no second crossing near a resonance).
    assert np.all(m[grid > 1.5 * f] < 1.0)
    return f, pm


def test_continuous_loops_cross_over_at_the_bandwidth_with_margin(design):
    fc, out = design
    for dof in out["dofs"]:
        loop = ct.tf(dof["num"], dof["den"]) * rigid_plant(dof["inertia"])
        f, pm = crossover_hz(loop)
        assert abs(f / fc - 1.0) < 0.03, (dof["name"], f)
        assert pm >= 30.0, (dof["name"], pm)
        # python-control's own margins agree.
        gm, pm_ct, wpc, wgc = ct.margin(loop)
        assert wgc / (2 * math.pi) == pytest.approx(f, rel=1e-3)
        assert pm_ct == pytest.approx(pm, abs=0.1)
        assert dof["phase_margin_deg"] == pytest.approx(pm, abs=0.1)
        closed = ct.feedback(loop, 1)
        assert np.all(np.real(ct.poles(closed)) < 0.0), (dof["name"], ct.poles(closed))


@pytest.mark.parametrize("delay_samples", [0, 1])
def test_discrete_loops_cross_over_at_the_bandwidth_with_margin(design, delay_samples):
    fc, out = design
    ts = out["Ts"]
    assert ts == pytest.approx(1e-4)
    for dof in out["dofs"]:
        plant = ct.c2d(rigid_plant(dof["inertia"]), ts, method="zoh")
        delay = ct.tf([1.0], [1.0] + [0.0] * delay_samples, ts)
        loop = discrete_controller(dof, ts) * plant * delay
        f, pm = crossover_hz(loop, ts=ts, f_hi=0.45 / ts)
        assert abs(f / fc - 1.0) < 0.03, (dof["name"], f)
        assert pm >= 30.0, (dof["name"], pm)
        # State-space closed loop: eigenvalues inside the unit circle.
        closed = ct.feedback(ct.ss(loop), 1)
        poles = np.linalg.eigvals(closed.A)
        assert np.all(np.abs(poles) < 1.0), (dof["name"], np.max(np.abs(poles)))


def test_discrete_sections_match_continuous_controller(design):
    """Tustin with prewarping: equal at the crossover, close at low frequency."""
    fc, out = design
    ts = out["Ts"]
    for dof in out["dofs"]:
        cc = ct.tf(dof["num"], dof["den"])
        cd = discrete_controller(dof, ts)
        for f, tol in [(fc, 1e-9), (fc / 10, 1e-4), (1.0, 1e-4)]:
            vc = complex(cc(2j * math.pi * f))
            vd = complex(cd(np.exp(2j * math.pi * f * ts)))
            assert abs(vd - vc) <= tol * abs(vc), (dof["name"], f, vc, vd)


def test_plant_gains_follow_the_command_line(dlpm_json):
    out = dlpm_json("controller", "--mass", "5.5", "--inertia", "0.05,0.06,0.11")
    gains = [d["inertia"] for d in out["dofs"]]
    assert gains == pytest.approx([5.5, 5.5, 5.5, 0.05, 0.06, 0.11])
    assert [d["name"] for d in out["dofs"]] == ["x", "y", "z", "rx", "ry", "rz"]
    for dof in out["dofs"]:
        loop = ct.tf(dof["num"], dof["den"]) * rigid_plant(dof["inertia"])
        f, _ = crossover_hz(loop)
        assert f == pytest.approx(9.5, rel=0.03)
