"""DLPMPlant.fmu alone in fmpy, without our controller: the plate hovers on the minimum-norm
levitation currents (eq. (6)) with the nearest-copy switching, and the readings are printed
with their units. It is the open-loop start of a controller of your own: what such a
controller reads and writes is in the user guide (`dlpm-cosim docs`), "The interface contract".

From anywhere, with the dlpm-cosim package installed (the wheel, or a checkout's .venv after
`cargo xtask dist`); the plant is the package's (`dlpm_cosim.fmu_path("plant")`) unless given:

    python plant_only.py [--plant DLPMPlant.fmu] [--x 0.02] [--y -0.01] [--time 0.05] [--realism]

Steps: 1. the plant at (x, y) at the nominal 1 mm air gap, its `sel[1..40]` from
`dlpm_cosim.switching.nearest_copy` (the coil array's rule, asked of the package's `dlpm`
tool); 2. the wrench per ampere of each amplifier, measured through the FMU: 1 A held until
the output `W` stops changing (`Plant.settled`), then the saved FMU state restored. The nominal
plant's amplifiers are ideal, and its first step's W is the settled one; with `--realism` they
follow their set-point through a 5 kHz first-order lag (32 µs), and since `W` is the wrench
averaged over the step, the first step reads 0.70 of the force per ampere and the fourth the
settled value; 3. the plate's mass from a held trial with and without a known force, each step
weighted by the force it applied; 4. the currents that carry the weight with the least ‖i‖₂;
5. `--time` seconds holding them, then the readings. Without feedback the plate drifts: the
force per ampere changes as the currents bend the plate, and with `--realism` the amplifiers'
lag at the start, the scattered magnets and the corner mass move it more.
"""
import argparse
import shutil
import tempfile

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from dlpm_cosim import fmu_path
from dlpm_cosim.switching import nearest_copy

G = 9.80665  # m/s², as the plant
H = 1e-4  # s, the communication step (the plant takes any)
HOLD_STEPS = 10  # steps a calibration trial holds its current at most: 1 ms, 31 time constants of the amplifiers
SETTLED = 1e-4  # relative change of the wrench from one step to the next below which it has settled


def names(base, n):
    return [f"{base}[{k}]" for k in range(1, n + 1)]


class Plant:
    """The FMU through fmpy's FMU2Slave, with the handful of calls this example needs."""

    def __init__(self, path, x, y, realism=False):
        self.md = read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.dir = tempfile.mkdtemp(prefix="plant-")
        extract(str(path), self.dir)
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName="plant")
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.setReal([self.vr["x0"], self.vr["y0"]], [x, y])
        self.fmu.setBoolean([self.vr["realism"]], [realism])
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        self.t = 0.0

    def get(self, *vars_):
        return np.array(self.fmu.getReal([self.vr[n] for n in vars_]))

    def step(self, currents, sel):
        self.fmu.setReal([self.vr[n] for n in names("i", 40)], list(currents))
        self.fmu.setInteger([self.vr[n] for n in names("sel", 40)], list(sel))
        self.fmu.doStep(currentCommunicationPoint=self.t, communicationStepSize=H)
        self.t += H

    def save(self):
        return self.fmu.getFMUstate(), self.t

    def restore(self, saved, free=True):
        self.fmu.setFMUstate(saved[0])
        if free:
            self.fmu.freeFMUstate(saved[0])
        self.t = saved[1]

    def trial(self, currents, sel, *vars_):
        """`vars_` after each of HOLD_STEPS steps holding `currents` (HOLD_STEPS x len(vars_)),
        then back to the state before it."""
        saved, out = self.save(), []
        for _ in range(HOLD_STEPS):
            self.step(currents, sel)
            out.append(self.get(*vars_))
        self.restore(saved)
        return np.array(out)

    def settled(self, currents, sel):
        """The wrench W once the amplifiers have settled on `currents`: the first of two steps
        in a row whose W differ by less than SETTLED (relative), then back to the state before.
        The nominal plant's amplifiers are ideal: its first step's W already is the settled one,
        at the very pose of the start. With `--realism` they lag (5 kHz, first order) and the
        first step's W is 0.70 of the settled one; the fourth is within 3e-5 of it."""
        saved = self.save()
        self.step(currents, sel)
        w = self.get(*names("W", 6))
        for _ in range(HOLD_STEPS):
            self.step(currents, sel)
            nxt = self.get(*names("W", 6))
            if np.abs(nxt - w).max() <= SETTLED * np.abs(w).max():
                break
            w = nxt
        else:
            raise RuntimeError(f"the wrench of {currents} did not settle in {HOLD_STEPS} steps")
        self.restore(saved)
        return w

    def gains(self, sel):
        """M^r (6 x 40): the settled wrench [N, N·m] of 1 A on each amplifier in turn."""
        return np.column_stack([self.settled(np.eye(40)[k], sel) for k in range(40)])

    def mass(self, mr, sel):
        """The plate's mass from the currents of a 1 N lift held HOLD_STEPS steps against none:
        a lift F_j over step j raises the plate at the end, T = HOLD_STEPS h, by
        Σ_j F_j h (T − (j − ½) h) / m more than the free fall."""
        unit_lift = np.linalg.pinv(mr) @ np.array([0, 0, 1.0, 0, 0, 0])
        ref = self.trial(np.zeros(40), sel, "W[3]", "q[3]")
        lift = self.trial(unit_lift, sel, "W[3]", "q[3]")
        lever = H * H * (HOLD_STEPS - np.arange(1, HOLD_STEPS + 1) + 0.5)
        return ((lift[:, 0] - ref[:, 0]) @ lever) / (lift[-1, 1] - ref[-1, 1])

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--plant", help="the plant FMU (default the package's, dlpm_cosim.fmu_path('plant'))")
    ap.add_argument("--x", type=float, default=0.0, help="initial x of the plate's centre of mass, m")
    ap.add_argument("--y", type=float, default=0.0, help="initial y, m")
    ap.add_argument("--time", type=float, default=0.05, help="seconds of hovering")
    ap.add_argument("--realism", action="store_true", help="the plant's model errors on (docs/design.md §3.7)")
    a = ap.parse_args()
    a.plant = a.plant or fmu_path("plant")

    p = Plant(a.plant, a.x, a.y, a.realism)
    try:
        sel = nearest_copy(a.x, a.y)
        wrench = names("W", 6)
        # 2. M^r: the wrench per ampere of each amplifier at this pose, once its amplifier has settled
        mr = p.gains(sel)
        # 3. the mass, from the rise a 1 N lift gives over HOLD_STEPS steps (each step weighted by
        # the force it applied: with --realism the amplifiers' lag is in it)
        mass = p.mass(mr, sel)
        weight = np.array([0, 0, mass * G, 0, 0, 0])
        # 4. the minimum-norm currents for the weight alone: eq. (6)
        i_lev = np.linalg.pinv(mr) @ weight
        q0 = p.get(*names("q", 6))
        # 5. hover. The selection stays that of the start: the currents were solved for those
        # coils. (A controller recomputes both every step from its estimate of the pose; ours
        # switches with a 0.5 mm hysteresis, since at y = 0 the plate sits exactly halfway
        # between two copies of amplifiers 9-12 and noise would flip them.)
        n = int(round(a.time / H))
        for _ in range(n):
            p.step(i_lev, sel)
        q = p.get(*names("q", 6))
        y = p.get(*names("y", 9))
        w = p.get(*wrench)
        gap = p.get("gap")[0]

        print(f"plant {a.plant} at x = {a.x} m, y = {a.y} m, realism {'on' if a.realism else 'off'}; "
              f"sel[1..40] = {' '.join(map(str, sel))}")
        print(f"largest force per ampere {np.abs(mr[:3]).max():.3f} N/A")
        print(f"measured mass {mass:.4f} kg; levitation currents peak {np.abs(i_lev).max():.3f} A, "
              f"‖i‖₂ {np.linalg.norm(i_lev):.3f} A")
        print(f"after {n * H:.3f} s holding them:")
        print(f"  interferometers y[1..3] (along x) [mm]: {' '.join(f'{v * 1e3:.6f}' for v in y[0:3])}")
        print(f"  interferometers y[4..6] (along y) [mm]: {' '.join(f'{v * 1e3:.6f}' for v in y[3:6])}")
        print(f"  interferometers y[7..9] (along z) [mm]: {' '.join(f'{v * 1e3:.6f}' for v in y[6:9])}")
        print(f"  air gap {gap * 1e3:.6f} mm")
        dq = q - q0
        print(f"  drift of the true pose q: x y z {' '.join(f'{v * 1e9:.3f}' for v in dq[:3])} nm, "
              f"rotations {' '.join(f'{v * 1e9:.3f}' for v in dq[3:])} nrad")
        print(f"  wrench W: force {' '.join(f'{v:.4f}' for v in w[:3])} N, torque "
              f"{' '.join(f'{v:.5f}' for v in w[3:])} N·m (weight {mass * G:.4f} N)")
        qf = p.get(*names("qf", 3))
        print(f"  modal coordinates qf[1..3]: {' '.join(f'{v:.3e}' for v in qf)} m·kg^0.5: these currents leave "
              "the modes free, so the plate bends (the z beams and the gap show it); the overactuated "
              "commutation of DLPMController.fmu keeps them at zero")
    finally:
        p.close()


if __name__ == "__main__":
    main()
