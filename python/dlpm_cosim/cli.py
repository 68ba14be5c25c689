"""The `dlpm-cosim` command (installed with the package) and the `dlpm` command (the package's
own `dlpm` tool, the physics from the command line).

    dlpm-cosim simulate [--stop-time 0.3] [--x 0] [--y -0.02] [--realism] [--csv PATH]
    dlpm-cosim reproduce [options]    the paper's experiments (as `cargo xtask reproduce`)
    dlpm-cosim sweep [options]        a robustness sweep on Dask (as `cargo xtask sweep`)
    dlpm-cosim calibrate [options]    fit the realism's uncertain magnitudes on Table II (calibration.json)
    dlpm-cosim fmu plant|controller|system|ssp [--fmi 3]    the path of an FMU (assembled on first use)
    dlpm-cosim build-controller SCRIPT.py [--dest DIR]       a controller of your own (pythonfmu) into an FMU
    dlpm-cosim docs                   where the user docs and the examples are

Each subcommand has `--help`. The FMUs and the tool are the installed package's, or a
checkout's build (`artefacts`).
"""
import argparse
import os
import sys
import time

from . import artefacts

# subcommands with a parser of their own: what follows their name goes to it unparsed here
_DELEGATED = {
    "reproduce": "the paper's experiments through fmpy: Tables II and III, figures, traces",
    "sweep": "a Monte-Carlo robustness sweep of experiments 1-3 on Dask (a LocalCluster by default)",
    "calibrate": "fit the realism's uncertain magnitudes on the paper's Table II (writes calibration.json)",
}


def _parser():
    ap = argparse.ArgumentParser(prog="dlpm-cosim", description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="command", metavar="COMMAND", required=True)
    s = sub.add_parser("simulate", help="a closed loop of the two FMUs through fmpy (default 0.3 s at y = -20 mm)",
                       description="The plant and the controller in a closed loop through fmpy (the Python "
                                   "master, Jacobi: one sample of delay, as a real controller's); prints the "
                                   "air gap and the pose at the end.")
    s.add_argument("--stop-time", type=float, default=0.3, help="simulated seconds (default 0.3)")
    s.add_argument("--x", type=float, default=0.0, help="x of the plate and its reference, m (default 0)")
    s.add_argument("--y", type=float, default=-0.02, help="y of the plate and its reference, m (default -0.02)")
    s.add_argument("--realism", action="store_true",
                   help="the plant's model errors on (magnet scatter, metrology offset, modulus, corner mass, amplifiers)")
    s.add_argument("--csv", metavar="PATH", help="write the trace (gzip CSV when PATH ends in .gz)")
    s.add_argument("--plant", metavar="FMU", help="a plant FMU (default the package's DLPMPlant.fmu)")
    s.add_argument("--controller", metavar="FMU", help="a controller FMU that keeps the interface (default ours)")
    b = sub.add_parser("build-controller", help="build a controller of your own written in Python (pythonfmu) into an FMU",
                       description="Builds the pythonfmu script SCRIPT (a class deriving from pythonfmu.Fmi2Slave, e.g. "
                                   "the template examples/my_controller/my_pd.py, `dlpm-cosim docs` says where it is) "
                                   "into an FMI 2.0 Co-Simulation FMU named after the class, and checks it keeps the "
                                   "controller's interface contract; prints its path.")
    b.add_argument("script", metavar="SCRIPT", help="the Python file of the controller")
    b.add_argument("--dest", default=".", help="folder for the FMU (default the current one)")
    sub.add_parser("docs", help="print where the user docs and the examples are",
                   description="Prints the folders of the user docs (README, user guide, design reference) and of "
                               "the examples that came with this installation.")
    for name, text in _DELEGATED.items():
        sub.add_parser(name, help=text, add_help=False)
    f = sub.add_parser("fmu", help="print the path of an FMU: plant, controller, system (container FMU) or ssp",
                       description="Prints the path of an FMU. The container FMU (system) and the SSP file "
                                   "are assembled from the two FMUs into the cache directory on first use.")
    f.add_argument("kind", choices=list(artefacts.FMU_FILES), help="which one")
    f.add_argument("--fmi", type=int, choices=(2, 3), default=2,
                   help="FMI version: 2 (default) or 3 (plant and controller; assembled on first use)")
    return ap


def _simulate(a):
    from . import master

    t0 = time.perf_counter()
    r = master.run(None, a.stop_time, plant_params={"x0": a.x, "y0": a.y, "realism": a.realism},
                   controller_params={"x_ref": a.x, "y_ref": a.y}, csv_path=a.csv,
                   plant=a.plant, controller=a.controller, keep=False)
    if r.skipped:
        print(f"note: the controller does not declare {', '.join(r.skipped)}: not set (ours only)")
    gap_mm = float(r["gap"][-1][0]) * 1e3
    q = [float(v) for v in r["q"][-1]]
    print(f"t = {float(r.t[-1]):.4f} s: air gap {gap_mm:.5f} mm; pose x {q[0] * 1e3:.6f} mm, y {q[1] * 1e3:.6f} mm, "
          f"z {q[2] * 1e3:.6f} mm, rotations {q[3] * 1e6:.3f}, {q[4] * 1e6:.3f}, {q[5] * 1e6:.3f} urad")
    if a.csv:
        print(f"wrote {a.csv}")
    print(f"wall time {time.perf_counter() - t0:.1f} s")
    if r.error is not None:
        print(f"simulate: the run stopped: {r.error}", file=sys.stderr)
        return 1
    return 0


def _build_controller(a):
    import pathlib

    from pythonfmu.builder import FmuBuilder

    from . import master

    fmu = FmuBuilder.build_FMU(a.script, dest=a.dest)
    variables = {v.name: v for v in master.model_description(fmu).modelVariables}
    master.check_contract("controller", variables, fmu)
    print(pathlib.Path(fmu).resolve())
    return 0


def _docs():
    docs, examples = artefacts.docs_dir(), artefacts.examples_dir()
    if docs is None and examples is None:
        print("dlpm-cosim docs: neither the docs nor the examples are here (an incomplete installation?)",
              file=sys.stderr)
        return 2
    if docs is not None:
        print(f"user docs:   {docs}  (README.md; guide.md: the user guide; design.md: the design reference)")
    if examples is not None:
        print(f"examples:    {examples}  (plant_only.py; my_controller/my_pd.py: a controller of your own)")
    return 0


def main(argv=None):
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv and argv[0] in _DELEGATED:
        import importlib

        # reproduce, sweep, calibrate: each module's own main and parser
        return importlib.import_module(f".{argv[0]}", __package__).main(argv[1:], prog=f"dlpm-cosim {argv[0]}")
    a = _parser().parse_args(argv)
    try:
        if a.command == "simulate":
            return _simulate(a)
        if a.command == "build-controller":
            return _build_controller(a)
        if a.command == "docs":
            return _docs()
        print(artefacts.fmu_path(a.kind, fmi=a.fmi))
        return 0
    except KeyError as e:
        print(f"dlpm-cosim {a.command}: error: {e.args[0]}", file=sys.stderr)
        return 2
    except (FileNotFoundError, ValueError) as e:
        print(f"dlpm-cosim {a.command}: error: {e}", file=sys.stderr)
        return 2


def dlpm_main():
    """The `dlpm` command: the package's `dlpm` tool (or `$DLPM_BIN`) with this command line.
    Not looked for on the PATH, where this command itself is."""
    for tool in (os.environ.get("DLPM_BIN"), artefacts.PACKAGE_DATA / "dlpm"):
        if tool and os.path.isfile(tool):
            os.execv(tool, [str(tool)] + sys.argv[1:])
    print(f"dlpm: the tool is not in {artefacts.PACKAGE_DATA} (not an installed wheel?) and DLPM_BIN is "
          "not set; in a checkout, `cargo run -p dlpm --`", file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main())
