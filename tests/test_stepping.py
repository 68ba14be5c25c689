"""Readings by time, not by step: the plant's outputs at an instant do not depend on how the
master divided time to get there (docs/design.md §3.5, `dlpm::rng::CounterNormal`).

The plant alone (realism on, noise on) is driven through fmpy's FMU2Slave on four step grids —
1e-4, 3e-4 and 1e-3 s and a random grid — with the same inputs: the reference input file's
currents held over 3 ms, so that every grid meets each change of the inputs. At their common
times every output must agree: the noise exactly (it is a function of the seed, the sensor
sample and the beam), the plate's motion to rounding, because the propagation is exact for
held inputs and only the coupling's midpoint pose depends on the step (measured ≤ 1e-17 m).
The tolerance, 1e-14 m, is 1/30 000 of the 0.3 nm noise: a reading with another deviate
fails it. A state saved mid-run and restored, then stepped on another grid, must give the
same outputs again.
"""
import numpy as np
import pytest

from dlpm_cosim import reference
from fmu_util import Slave

T_HOLD = 3e-3  # the inputs change only at multiples of this (the grids' common multiple)
T_END = 0.03
TS = 1e-4  # the sensors' sample period (the grid of the noise)
TOL_M = 1e-14
OUTPUTS = [f"y[{k}]" for k in range(1, 10)] + [f"zaux[{k}]" for k in range(1, 26)] + \
    [f"offset_meas[{k}]" for k in range(1, 7)] + [f"q[{k}]" for k in range(1, 7)] + ["gap"]


@pytest.fixture(scope="module")
def inputs(repo_root):
    _, in_names, u, _, _, _ = reference.load(repo_root, "DLPMPlant")
    return in_names, u


def _grid(kind):
    """The communication points as (sample index or None, time): times on the sensors' grid
    are the exact doubles k·1e-4 a master computes, so that common instants compare by index."""
    if kind == "random":
        rng = np.random.default_rng(5)
        on = set(rng.choice(int(T_END / TS), size=60, replace=False).tolist())
        on |= {round(k * T_HOLD / TS) for k in range(int(T_END / T_HOLD) + 1)}
        pts = [(k, k * TS) for k in sorted(on)]
        off = [(None, t) for t in rng.uniform(0.0, T_END, size=60)]
        return sorted(pts + off, key=lambda p: p[1])
    h = {"1e-4": 1, "3e-4": 3, "1e-3": 10}[kind]
    return [(k, k * TS) for k in range(0, int(round(T_END / TS)) + 1, h)]


class Run:
    """One plant instance stepped over a grid; `out[k]` is the outputs at sample time k·TS."""

    def __init__(self, dist_dir, inputs):
        self.s = Slave(dist_dir / "DLPMPlant.fmu")
        self.s.init(x0=0.0, y0=-0.02, realism=True, seed=3)
        names, self.u = inputs
        self.vr_in = [self.s.vr[n] for n in names]
        self.n_real = sum(1 for n in names if n.startswith("i["))
        self.vr_out = [self.s.vr[n] for n in OUTPUTS]
        self.t = 0.0
        self.out = {0: np.array(self.s.fmu.getReal(self.vr_out))}

    def step_through(self, points):
        fmu = self.s.fmu
        for k, t in points:
            if t <= self.t:
                continue
            row = self.u[int(round(np.floor(self.t / T_HOLD + 1e-9) * T_HOLD / TS))]
            fmu.setReal(self.vr_in[: self.n_real], list(row[: self.n_real]))
            fmu.setInteger(self.vr_in[self.n_real:], [int(v) for v in row[self.n_real:]])
            fmu.doStep(self.t, t - self.t)
            self.t = t
            if k is not None:
                self.out[k] = np.array(fmu.getReal(self.vr_out))
        return self


def _assert_same(a, b, what):
    common = sorted(set(a.out) & set(b.out))
    assert len(common) >= 10, what
    worst = max(np.max(np.abs(a.out[k] - b.out[k])) for k in common)
    assert worst <= TOL_M, f"{what}: outputs differ by {worst:.3e} at common times"
    return len(common)


def test_outputs_at_an_instant_do_not_depend_on_the_masters_steps(dist_dir, inputs):
    ref = Run(dist_dir, inputs).step_through(_grid("1e-4"))
    # the noise is there: without it the comparison would prove nothing
    y = np.array([ref.out[k][:9] for k in sorted(ref.out)])
    assert np.std(np.diff(y[:, 6])) > 1e-10
    for kind in ("3e-4", "1e-3", "random"):
        _assert_same(ref, Run(dist_dir, inputs).step_through(_grid(kind)), f"grid {kind}")


def test_a_restored_state_gives_the_same_outputs_on_another_grid(dist_dir, inputs):
    ref = Run(dist_dir, inputs).step_through(_grid("1e-4"))
    r = Run(dist_dir, inputs)
    k_save = 120  # 12 ms, inside an input hold
    r.step_through([p for p in _grid("1e-4") if p[0] <= k_save])
    state = r.s.fmu.getFMUstate()
    r.step_through([p for p in _grid("3e-4") if p[1] > r.t])  # on to the end, then back
    r.s.fmu.setFMUstate(state)
    r.t, r.out = k_save * TS, {}
    r.step_through([p for p in _grid("1e-3") if p[0] > k_save] + [(300, 300 * TS)])
    n = _assert_same(ref, r, "restored at 12 ms, stepped at 1e-3")
    assert n >= 18
