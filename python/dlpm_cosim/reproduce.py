"""The paper's experiments through fmpy: prints Tables II and III, writes OUT/tables.json,
OUT/fig6_standstill.png, OUT/fig7_motion.png and OUT/traces/*.csv.gz (OUT: --out, default out).

`dlpm-cosim reproduce [options]` (the installed package's FMUs and tool), `cargo xtask reproduce
[options]` in a checkout (which builds the release FMUs first and gives them with --dist and
--dlpm), or `python -m dlpm_cosim.reproduce`. The options are the same everywhere: xtask checks
them before its build, and tests/test_xtask_help.py keeps its list and this parser's the same.
"""
import argparse
import concurrent.futures
import json
import pathlib
import sys
import time

from . import artefacts, csvfast, experiments


REALISMS = ("calibrated", "typical", "nominal")


def realism_of(name, calibration=None, out=None):
    """`experiments.run_all`'s realism of a name of REALISMS, and the calibration file it came from
    (None but for calibrated): calibrated writes the calibration's plant `config` into `out` and
    gives that file's path."""
    if name != "calibrated":
        return name == "typical", None
    from . import calibrate
    path = pathlib.Path(calibration) if calibration else calibrate.SHIPPED
    cfg = json.loads(path.read_text())["plant_config"]
    target = pathlib.Path(out) / "plant_config_calibrated.json"
    target.write_text(json.dumps(cfg, indent=2))
    return str(target.resolve()), str(path)


def parser(prog="python -m dlpm_cosim.reproduce"):
    ap = argparse.ArgumentParser(prog=prog, description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default="out", help="output folder (default out)")
    ap.add_argument("--capture", type=float, default=6.0, help="recorded seconds per run (default 6, the paper's)")
    ap.add_argument("--settle", type=float, default=2.5, help="seconds each run settles before recording (default 2.5)")
    ap.add_argument("--realism", choices=REALISMS, default="calibrated",
                    help="the plant's model errors (design.md section 3.7, `dlpm-cosim docs`): calibrated (default; the typical "
                         "ones with the magnitudes `calibrate` fitted on Table II, read from --calibration), "
                         "typical (the physically typical magnitudes, uncalibrated) or nominal (plant = "
                         "controller model)")
    ap.add_argument("--calibration", default=None,
                    help="calibration.json of `calibrate` for --realism calibrated (default: the package's own)")
    ap.add_argument("--nominal", action="store_true", help="realism off (plant = controller model): --realism nominal")
    ap.add_argument("--drive", choices=("model", "identified"), default="model",
                    help="where Exp. 2-4 drive: model (default, the paper's: the controller model's frequency, "
                         "Table I) or identified (the plant's resonance, found by a stepped sine first)")
    ap.add_argument("--workers", type=int, default=2,
                    help="worker processes that run the experiments side by side (default 2; one per core)")
    ap.add_argument("--only", choices=["standstill", "motion"], help="one kind of experiment")
    ap.add_argument("--beyond", action="store_true",
                    help="also Exp. 4 (beyond the paper): the disturbance damped by modal feedback, no feedforward")
    ap.add_argument("--learn-trials", type=int, default=1,
                    help="trials of the learned feedforward (ILC) for the motion runs (default 1); 0: the paper's "
                         "controller")
    ap.add_argument("--no-traces", action="store_true", help="write no out/traces/ (24 runs, 365 MB)")
    ap.add_argument("--no-offset-reading", action="store_true",
                    help="leave the plant's offset reading unconnected: the controller commutates at its estimate "
                         "in the metrology frame")
    ap.add_argument("--resettle", type=float, default=experiments.RESETTLE_S,
                    help="the runs at one position share their first SETTLE - RESETTLE s (Exp. 1's settings, one FMU "
                         "state), then each settles RESETTLE s with its own (default %(default)g); 0: every run "
                         "settles from rest")
    ap.add_argument("--controller", metavar="FMU",
                    help="a controller FMU of your own instead of ours; refused, with everything it lacks named at "
                         "once, unless it declares what the experiments set (ff_oa, commutation, traj_dx, config, ...)")
    ap.add_argument("--shared-scale", action="store_true",
                    help="Exp. 3's maps on Exp. 2's colour scale (default: each its own)")
    # given by `cargo xtask reproduce`: its fresh build
    ap.add_argument("--dist", default=None, help=argparse.SUPPRESS)
    ap.add_argument("--dlpm", default=None, help=argparse.SUPPRESS)
    return ap


def _with_controller(dist, a, kinds, realism, out):
    """OUT/fmus/, holding the plant of `dist` and the controller `a.controller` (links, under the
    names the experiments take), after checking that the controller declares every parameter the
    experiments of `kinds` set under `realism` (the runs' own, `experiments.plant_realism`;
    `master.check_controller`: one message naming all it lacks)."""
    import os

    from . import master, sweep

    ctrl = pathlib.Path(a.controller).resolve()
    if not ctrl.is_file():
        raise FileNotFoundError(f"--controller: no FMU at {ctrl}")
    exps = experiments.PAPER_EXPS + (("exp4",) if a.beyond else ())
    params = [experiments.scenario(k, sweep.ANY_CHOICE, e, realism, a.settle, a.capture)[1] for k in kinds for e in exps]
    if "motion" in kinds and a.learn_trials > 0:
        params.append({"config": "<the feedforward learned on our controller; --learn-trials 0: none>"})
    master.check_controller(ctrl, params)
    folder = pathlib.Path(out) / "fmus"
    folder.mkdir(exist_ok=True)
    for name, target in (("DLPMPlant.fmu", pathlib.Path(dist, "DLPMPlant.fmu").resolve()),
                         ("DLPMController.fmu", ctrl)):
        (folder / name).unlink(missing_ok=True)
        os.symlink(target, folder / name)
    return folder


def main(argv=None, prog=None):
    a = (parser(prog) if prog else parser()).parse_args(argv)
    found = artefacts.tools(a, "reproduce")
    if found is None:
        return 2
    dist, dlpm_bin = found
    t0 = time.perf_counter()
    out = pathlib.Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    kinds = (a.only,) if a.only else ("standstill", "motion")
    realism_name = "nominal" if a.nominal else a.realism
    try:
        realism, calibration = realism_of(realism_name, a.calibration, out)
    except (OSError, ValueError, KeyError) as e:
        print(f"reproduce: error: --calibration: {e}", file=sys.stderr)
        return 2
    if a.controller:
        try:
            dist = _with_controller(dist, a, kinds, realism, out)
        except (ValueError, FileNotFoundError) as e:
            print(f"reproduce: error: {e}", file=sys.stderr)
            return 2
    print(f"trace CSV formatter: {csvfast.BACKEND}")
    # a figure is drawn as soon as the runs of its kind are done, while the pool goes on: on a
    # thread of its own, so that the scheduler hands the workers their next jobs meanwhile
    drawer = concurrent.futures.ThreadPoolExecutor(1, thread_name_prefix="figures")
    drawn = []
    print(f"realism: {realism_name}" + (f" ({calibration})" if calibration else "") + f"; drive: {a.drive}")
    choices, results = experiments.run_all(dist, dlpm_bin, out, realism=realism, identify=a.drive == "identified",
                                           settle_s=a.settle, capture_s=a.capture, workers=a.workers,
                                           kinds=kinds, learn_trials=a.learn_trials, traces=not a.no_traces,
                                           offset_reading=not a.no_offset_reading, resettle_s=a.resettle,
                                           exps=experiments.PAPER_EXPS + (("exp4",) if a.beyond else ()),
                                           on_kind_done=lambda kind, c, r: drawn.append(drawer.submit(
                                               experiments.figure, kind, c, dict(r), out,
                                               shared_scale=a.shared_scale)))
    for f in drawn:
        f.result()
    drawer.shutdown()
    t = experiments.tables(choices, results)
    t["settings"] = {"realism": realism_name, "calibration": calibration, "drive": a.drive, "capture_s": a.capture, "settle_s": a.settle, "resettle_s": a.resettle,
                     "learn_trials": a.learn_trials, "trace_csv_formatter": csvfast.BACKEND,
                     "beyond": a.beyond, "traces": not a.no_traces, "offset_reading": not a.no_offset_reading}
    t["learning"] = {k: r.get("report") for k, r in results.items() if k.startswith("learn_")}
    t["errors"] = {k: r["error"] for k, r in results.items() if r["error"]}
    t["tracking"] = {k: {"rms_qhat_minus_r": r.get("rms_error_qhat_minus_r"),
                         "peak_qhat_minus_r": r.get("peak_error_qhat_minus_r"),
                         "peak_below_100hz": r.get("peak_error_below_100hz"),
                         "rms_true_minus_r": r.get("rms_error_true_minus_r"),
                         "peak_true_minus_r": r.get("peak_error_true_minus_r"),
                         "edge_peak_qhat_minus_r": r.get("edge_peak_qhat_minus_r"),
                         "edge_peak_true_minus_r": r.get("edge_peak_true_minus_r")}
                     for k, r in results.items() if not k.startswith(("learn_", "ident_", "settle_"))}
    t["identification"] = {k: r for k, r in results.items() if k.startswith("ident_")}
    (out / "tables.json").write_text(json.dumps(t, indent=2))
    # the Markdown beside the paper's that the README and docs/results.md show
    (out / "tables.md").write_text(experiments.markdown_table(t) + "\n")
    print()
    print(experiments.format_tables(t))
    print()
    print(experiments.format_tracking(t))
    if t["errors"]:
        print("\nruns that stopped with an error (traces kept up to the error):")
        for k, e in t["errors"].items():
            print(f"  {k}: {e}")
    figs = [out / {"standstill": "fig6_standstill.png", "motion": "fig7_motion.png"}[k] for k in kinds]
    traces = "" if a.no_traces else f", {out / 'traces'}/"
    print(f"\nwrote {out / 'tables.json'}, {out / 'tables.md'}, {', '.join(map(str, figs))}{traces}")
    print(f"wall time of the experiments: {time.perf_counter() - t0:.1f} s")
    return 1 if t["errors"] else 0


if __name__ == "__main__":
    sys.exit(main())
