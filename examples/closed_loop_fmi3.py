"""The FMI 3.0 pair (dist/fmi3/) in a closed loop through fmpy's FMU3Slave, without the project's
Python package: what an FMI 3.0 master does with these FMUs. Each array (`y`, `i`, `sel`) is
one variable and moves in one call.

From anywhere: by default the FMI 3.0 FMUs of the installed dlpm-cosim package
(`dlpm_cosim.fmu_path(..., fmi=3)`, its one use of the package), else those of `--dist DIR`
(`DIR/fmi3/`, e.g. a checkout's `dist` after `cargo xtask dist`):

    python closed_loop_fmi3.py [--dist DIR] [--y -0.02] [--time 0.3]

The order is the project master's (Jacobi: both FMUs' outputs at t_k, then the exchange, then
both steps; one sample of delay, as a real controller's), so the outputs are, bit for bit, those
of the FMI 2.0 pair under that order (tests/test_fmi3.py checks it).
"""
import argparse
import pathlib
import shutil
import tempfile

from fmpy import extract, read_model_description
from fmpy.fmi3 import FMU3Slave


class Fmu:
    def __init__(self, path, name):
        self.md = read_model_description(str(path))
        self.dir = tempfile.mkdtemp()
        extract(str(path), self.dir)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.n = {v.name: int(v.dimensions[0].start) if v.dimensions else 1 for v in self.md.modelVariables}
        self.fmu = FMU3Slave(guid=self.md.guid, unzipDirectory=self.dir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate()

    def get(self, name):
        return self.fmu.getFloat64([self.vr[name]], self.n[name])

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dist", help="folder with fmi3/DLPMPlant.fmu and fmi3/DLPMController.fmu (default the "
                                   "installed package's FMI 3.0 FMUs)")
    ap.add_argument("--y", type=float, default=-0.02, help="y of the plate and of the reference, m")
    ap.add_argument("--time", type=float, default=0.3, help="simulated time, s")
    a = ap.parse_args()
    if a.dist:
        paths = [pathlib.Path(a.dist) / "fmi3" / f"DLPM{n}.fmu" for n in ("Plant", "Controller")]
    else:
        from dlpm_cosim import fmu_path

        paths = [fmu_path(k, fmi=3) for k in ("plant", "controller")]
    plant, ctrl = Fmu(paths[0], "plant"), Fmu(paths[1], "controller")
    h = 1e-4
    try:
        plant.fmu.setFloat64([plant.vr["y0"]], [a.y])
        ctrl.fmu.setFloat64([ctrl.vr["y_ref"]], [a.y])
        plant.fmu.enterInitializationMode(startTime=0.0)
        ctrl.fmu.enterInitializationMode(startTime=0.0)
        plant.fmu.exitInitializationMode()
        ctrl.fmu.setFloat64([ctrl.vr["y"]], plant.get("y"))  # the controller starts from the first readings
        ctrl.fmu.exitInitializationMode()
        for k in range(round(a.time / h)):
            y = plant.get("y")
            i = ctrl.get("i")
            sel = ctrl.fmu.getInt32([ctrl.vr["sel"]], 40)
            ctrl.fmu.setFloat64([ctrl.vr["y"]], y)
            plant.fmu.setFloat64([plant.vr["i"]], i)
            plant.fmu.setInt32([plant.vr["sel"]], sel)
            ctrl.fmu.doStep(k * h, h)
            plant.fmu.doStep(k * h, h)
        q = plant.get("q")
        print(f"gap {plant.get('gap')[0] * 1e3:.5f} mm, pose x y z = {q[0]:.3g} {q[1]:.6g} {q[2]:.6g} m")
    finally:
        plant.close()
        ctrl.close()


if __name__ == "__main__":
    main()
