"""Settle once, then run several experiments on from that FMU state: the plain FMI 2.0 calls any
master can make (here through fmpy's FMU2Slave, with a Jacobi loop of our own), no
`dlpm_cosim.master`.

The pair levitates the plate at mode 1's position (0, -20) mm with the disturbance amplifier
out of the commutation, as in Exp. 1, for `--settle` seconds. Both FMUs' states are saved there
(fmi2GetFMUstate, fmi2SerializeFMUstate: plain bytes, which could go to another process or
machine). Then three experiments each restore them (fmi2DeSerializeFMUstate, fmi2SetFMUstate),
set the controller's tunable parameters (fmi2SetReal/fmi2SetBoolean: `dist_amp`, `ff_oa`),
settle `--resettle` s more and record `--record` s of the 25 auxiliary beams, post-processed as
the paper's eq. (14) (`dlpm_cosim.analysis`):

- Exp. 1: no disturbance;
- Exp. 2: 0.3 A at the plant's mode 1 on amplifier 11, no feedforward;
- Exp. 3: the same with the overactuation feedforward (13).

From anywhere, with the dlpm-cosim package installed (its FMUs by default: the wheel's, or a
checkout's dist/ after `cargo xtask dist`):

    python fork_experiments.py [--dist DIR] [--settle 1.5] [--resettle 0.5] [--record 0.5]

It prints e_l2 of each and the reduction of eq. (15); with the defaults Exp. 2 is thousands of
nm, Exp. 3 tens, as in Table II (whose runs are 6 s long: `cargo xtask reproduce`). The
disturbance is driven at 222.1 Hz, the plant's resonance with the realism on as the
reproduction's stepped sine finds it (the model's mode is at 226.5 Hz).
"""
import argparse
import pathlib
import shutil
import sys
import tempfile

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from dlpm_cosim import analysis, artefacts, experiments

H = 1e-4  # s, the communication step: the controller's sample time


def names(base, n):
    return [f"{base}[{k}]" for k in range(1, n + 1)]


class Unit:
    """One FMU through fmpy's FMU2Slave: value references by name, typed sets."""

    def __init__(self, path, name, params):
        self.md = read_model_description(str(path))
        self.var = {v.name: v for v in self.md.modelVariables}
        self.dir = tempfile.mkdtemp(prefix=f"{name}-")
        extract(str(path), self.dir)
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        self.set(params)
        self.fmu.enterInitializationMode()

    def vr(self, names_):
        return [self.var[n].valueReference for n in names_]

    def set(self, params):
        for name, value in params.items():
            v = self.var[name]
            if v.type == "Real":
                self.fmu.setReal([v.valueReference], [float(value)])
            elif v.type == "Integer":
                self.fmu.setInteger([v.valueReference], [int(value)])
            else:
                self.fmu.setBoolean([v.valueReference], [bool(value)])

    def save(self):
        """Both steps of saving: the state, then its bytes (the state handle freed)."""
        state = self.fmu.getFMUstate()
        data = self.fmu.serializeFMUstate(state)
        self.fmu.freeFMUstate(state)
        return data

    def restore(self, data):
        state = self.fmu.deSerializeFMUstate(data)
        self.fmu.setFMUstate(state)
        self.fmu.freeFMUstate(state)

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


class Loop:
    """The pair in a Jacobi loop: at t_k both FMUs' outputs are read, handed over, and both step."""

    def __init__(self, plant, ctrl):
        self.plant, self.ctrl = plant, ctrl
        self.p_y, self.c_y = plant.vr(names("y", 9)), ctrl.vr(names("y", 9))
        self.p_off, self.c_off = plant.vr(names("offset_meas", 6)), ctrl.vr(names("offset_meas", 6))
        self.c_i, self.p_i = ctrl.vr(names("i", 40)), plant.vr(names("i", 40))
        self.c_sel, self.p_sel = ctrl.vr(names("sel", 40)), plant.vr(names("sel", 40))
        self.zaux = plant.vr(names("zaux", 25))

    def run(self, k0, k1, record_from=None):
        """Steps k0 .. k1 - 1 (t = k H); returns zaux of the steps from `record_from` on."""
        p, c = self.plant.fmu, self.ctrl.fmu
        rows = []
        for k in range(k0, k1):
            t = k * H
            y, off = p.getReal(self.p_y), p.getReal(self.p_off)
            i, sel = c.getReal(self.c_i), c.getInteger(self.c_sel)
            if record_from is not None and k >= record_from:
                rows.append(p.getReal(self.zaux))
            c.setReal(self.c_y, y)
            c.setReal(self.c_off, off)
            p.setReal(self.p_i, i)
            p.setInteger(self.p_sel, sel)
            c.doStep(currentCommunicationPoint=t, communicationStepSize=H)
            p.doStep(currentCommunicationPoint=t, communicationStepSize=H)
        return np.array(rows)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dist", type=pathlib.Path, help="folder of the FMUs (default the package's, "
                                                     "dlpm_cosim.artefacts.dist_dir())")
    ap.add_argument("--settle", type=float, default=1.5, help="the common settling, s (default 1.5)")
    ap.add_argument("--resettle", type=float, default=0.5, help="each experiment's own settling, s (default 0.5)")
    ap.add_argument("--record", type=float, default=0.5, help="recorded per experiment, s (default 0.5)")
    a = ap.parse_args(argv)
    a.dist = a.dist or artefacts.dist_dir()
    for f in ("DLPMPlant.fmu", "DLPMController.fmu"):
        if not (a.dist / f).is_file():
            print(f"fork_experiments: no {a.dist / f} (`cargo xtask dist` writes it)", file=sys.stderr)
            return 2
    x, y, amplifier, f_dist = 0.0, -0.02, 11, 222.1
    plant = Unit(a.dist / "DLPMPlant.fmu", "plant", {"x0": x, "y0": y, "realism": True, "seed": 1})
    ctrl = Unit(a.dist / "DLPMController.fmu", "controller",
                {"x_ref": x, "y_ref": y, "dist_coil": amplifier, "dist_freq": f_dist,
                 "amplifier_bandwidth": experiments.AMPLIFIER_BANDWIDTH_HZ})
    try:
        # initialisation: the controller starts from the plant's first readings
        plant.fmu.exitInitializationMode()
        ctrl.fmu.setReal(ctrl.vr(names("y", 9)), plant.fmu.getReal(plant.vr(names("y", 9))))
        ctrl.fmu.setReal(ctrl.vr(names("offset_meas", 6)), plant.fmu.getReal(plant.vr(names("offset_meas", 6))))
        ctrl.fmu.exitInitializationMode()
        loop = Loop(plant, ctrl)
        k_fork = int(round(a.settle / H))
        loop.run(0, k_fork)
        saved = plant.save(), ctrl.save()
        print(f"settled {a.settle:g} s at ({x * 1e3:g}, {y * 1e3:g}) mm; FMU states saved: plant {len(saved[0])} B, "
              f"controller {len(saved[1])} B")
        k_rec = k_fork + int(round(a.resettle / H))
        k_end = k_rec + int(round(a.record / H))
        e = {}
        for exp, tuned in (("Exp. 1", {"dist_amp": 0.0, "ff_oa": False}),
                           ("Exp. 2", {"dist_amp": experiments.DIST_A, "ff_oa": False}),
                           ("Exp. 3", {"dist_amp": experiments.DIST_A, "ff_oa": True})):
            plant.restore(saved[0])
            ctrl.restore(saved[1])
            ctrl.set(tuned)  # tunable: acts from the controller's next sample
            z = loop.run(k_fork, k_end, record_from=k_rec)
            e[exp] = analysis.e_l2(z, experiments.AUX_X, experiments.AUX_Y, 1.0 / H) * 1e9
            print(f"{exp}: {tuned}, from t = {k_fork * H:g} s, recorded {k_rec * H:g} .. {k_end * H:g} s: "
                  f"e_l2 = {e[exp]:.2f} nm")
        print(f"reduction (15): {analysis.relative_reduction_pct(e['Exp. 1'], e['Exp. 2'], e['Exp. 3']):.2f} %")
    finally:
        plant.close()
        ctrl.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
