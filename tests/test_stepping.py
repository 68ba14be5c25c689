"""Readings by time, not by step: the plant's outputs at an instant do not depend on how the
master divided time to get there (docs/design.md §3.5, `dlpm::rng::CounterNormal`).

The plant alone is driven through fmpy's FMU2Slave on four step grids — 1e-4, 3e-4 and 1e-3 s
and a random grid — with the same inputs: the reference input file's currents held over 3 ms,
so that every grid meets each change of the inputs. At the grids' common times:
- the noise is the same deviates, exactly: the readings with noise minus those of the same run
  without it agree to 1e-15 m (rounding of 8 mm values is 2e-18 m; another deviate differs by
  about 0.4 nm), and the quantised offset reading is equal, with the realism on;
- every output agrees to the plant's own discretisation, with the realism off (ideal
  amplifiers, so only the coupling's midpoint pose depends on the step, O(h²) in the current
  jumps: measured at h = 1e-3 s ≤ 3.9e-11 m on the readings, positions and gap and
  1.8e-10 rad on ψ over these 30 ms of the reference inputs; the test prints them). The bound
  is 1e-10 m, a quarter of the difference another deviate would make, and for the angles that
  over the lever arm of the plate's mirrors and beams (0.15 m): 6.7e-10 rad, the rotation that
  moves a reading by 1e-10 m. With the realism's 5 kHz amplifiers the motion itself depends on
  the step (the wrench of a step is its average current's, held: O(h²·Δi), 30 nm after these
  3 ms jumps of several amperes at h = 3e-4 s), which is the model's time discretisation, not noise.
A state saved mid-run and restored, then stepped on another grid, gives the same again.
"""
import numpy as np
import pytest

from dlpm_cosim import reference
from fmu_util import Slave

T_HOLD = 3e-3  # the inputs change only at multiples of this (the grids' common multiple)
T_END = 0.03
TS = 1e-4  # the sensors' sample period (the grid of the noise)
OUTPUTS = [f"y[{k}]" for k in range(1, 10)] + [f"zaux[{k}]" for k in range(1, 26)] + \
    [f"offset_meas[{k}]" for k in range(1, 7)] + [f"q[{k}]" for k in range(1, 7)] + ["gap"]


@pytest.fixture(scope="module")
def inputs(repo_root):
    _, in_names, u, _, _, _ = reference.load(repo_root, "DLPMPlant")
    return in_names, u


def _grid(kind):
    """The communication points as (sample index or None, time); common instants compare by
    the sample index."""
    if kind == "random":
        rng = np.random.default_rng(5)
        on = set(rng.choice(int(T_END / TS), size=60, replace=False).tolist())
        on |= {round(k * T_HOLD / TS) for k in range(int(T_END / T_HOLD) + 1)}
        pts = [(k, k * TS) for k in sorted(on)]
        off = [(None, t) for t in rng.uniform(0.0, T_END, size=60)]
        return sorted(pts + off, key=lambda p: p[1])
    if kind == "3e-4":
        # a master that adds its step to its time (t += h), as many do: 3 × 1e-4 accumulated
        # is not 3e-4, and 53 of these 100 points fall just below their sample time
        pts, t = [(0, 0.0)], 0.0
        for k in range(3, int(round(T_END / TS)) + 1, 3):
            t += 3e-4
            pts.append((k, t))
        return pts
    h = {"1e-4": 1, "1e-3": 10}[kind]
    return [(k, k * TS) for k in range(0, int(round(T_END / TS)) + 1, h)]


class Run:
    """One plant instance stepped over a grid; `out[k]` is the outputs at sample time k·TS."""

    def __init__(self, dist_dir, inputs, realism, noise=None):
        self.s = Slave(dist_dir / "DLPMPlant.fmu")
        extra = {} if noise is None else {"noise_lifm": noise}
        self.s.init(x0=0.0, y0=-0.02, realism=realism, seed=3, **extra)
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
            row = self.u[int(np.floor(self.t / T_HOLD + 1e-6)) * int(round(T_HOLD / TS))]
            fmu.setReal(self.vr_in[: self.n_real], list(row[: self.n_real]))
            fmu.setInteger(self.vr_in[self.n_real:], [int(v) for v in row[self.n_real:]])
            fmu.doStep(self.t, t - self.t)
            self.t = t
            if k is not None:
                self.out[k] = np.array(fmu.getReal(self.vr_out))
        return self


READINGS = slice(0, 34)
OFFSET = slice(34, 40)
# the bound of the discretisation test per output: 1e-10 m, and for the angles q[4..6] the
# rotation that moves a point 0.15 m away (the mirrors, the beams) by as much
LEVER_M = 0.15
BOUND = np.array([1e-10 / LEVER_M if n in ("q[4]", "q[5]", "q[6]") else 1e-10 for n in OUTPUTS])
ANGLES = [OUTPUTS.index(n) for n in ("q[4]", "q[5]", "q[6]")]
OTHERS = [k for k in range(len(OUTPUTS)) if k not in ANGLES]


def _worst(a, b, part=slice(None), scale=1.0):
    """The largest difference at the common times, each output divided by `scale`."""
    common = sorted(set(a) & set(b))
    assert len(common) >= 10
    return max(np.max(np.abs(a[k][part] - b[k][part]) / scale) for k in common)


def _noise(dist_dir, inputs, grid):
    """The noise of the readings on `grid` (with minus without, same run otherwise), and the
    outputs with noise."""
    noisy = Run(dist_dir, inputs, True).step_through(grid)
    clean = Run(dist_dir, inputs, True, noise=0.0).step_through(grid)
    return {k: noisy.out[k][READINGS] - clean.out[k][READINGS] for k in noisy.out}, noisy.out


def test_the_noise_at_an_instant_does_not_depend_on_the_masters_steps(dist_dir, inputs):
    ref, ref_out = _noise(dist_dir, inputs, _grid("1e-4"))
    # there is noise to compare: 0.3 nm RMS per reading
    assert 0.2e-9 < np.std(np.concatenate(list(ref.values()))) < 0.4e-9
    assert np.any(np.abs(np.concatenate([o[OFFSET] for o in ref_out.values()])) > 0)
    for kind in ("3e-4", "1e-3", "random"):
        noise, out = _noise(dist_dir, inputs, _grid(kind))
        assert _worst(ref, noise) <= 1e-15, f"grid {kind}: another noise at common times"
        assert _worst(ref_out, out, OFFSET) == 0.0, f"grid {kind}: another offset reading"


def test_every_output_at_an_instant_agrees_to_the_plants_discretisation(dist_dir, inputs):
    ref = Run(dist_dir, inputs, False).step_through(_grid("1e-4"))
    for kind in ("3e-4", "1e-3", "random"):
        other = Run(dist_dir, inputs, False).step_through(_grid(kind))
        worst = _worst(ref.out, other.out, scale=BOUND)
        print(f"grid {kind}: outputs in m {_worst(ref.out, other.out, OTHERS):.2e}, "
              f"angles {_worst(ref.out, other.out, ANGLES):.2e} rad")
        assert worst <= 1.0, f"grid {kind}: outputs differ by {worst:.3f}x the bound at common times"


def test_a_restored_state_gives_the_same_outputs_on_another_grid(dist_dir, inputs):
    ref = Run(dist_dir, inputs, False).step_through(_grid("1e-4"))
    r = Run(dist_dir, inputs, False)
    k_save = 120  # 12 ms, inside an input hold
    r.step_through([p for p in _grid("1e-4") if p[0] <= k_save])
    state = r.s.fmu.getFMUstate()
    r.step_through([p for p in _grid("3e-4") if p[1] > r.t])  # on to the end, then back
    r.s.fmu.setFMUstate(state)
    r.t, r.out = k_save * TS, {}
    r.step_through([p for p in _grid("1e-3") if p[0] > k_save] + [(300, 300 * TS)])
    assert len(r.out) >= 18
    worst = _worst(ref.out, r.out, scale=BOUND)
    assert worst <= 1.0, f"restored at 12 ms, stepped at 1e-3: outputs differ by {worst:.3f}x the bound"
