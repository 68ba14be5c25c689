"""Robustness sweeps: the paper's experiments 1-3 over many draws and magnitudes of the plant's
model error, on Dask distributed (`cargo xtask sweep`, `python -m dlpm_cosim.sweep`).

One task per (scale, seed, kind, mode): Exp. 1, 2 and 3 of that kind and mode
(`experiments.scenario`, the modal choice of `experiments.modal_choice`), one after the other in
one Dask worker through `master.run`, with the plant's realism drawn from `seed` and every
magnitude of it multiplied by `scale` (the plant's `realism_scale`, docs/design.md §3.7). A task
is a pure function of its arguments: the seed draws the magnets and the noise, nothing else is
random, so a task run twice (a retry after a worker died, a resumed sweep) gives the same numbers
to the last bit.

The client appends each task's row to DIR/results.csv as soon as its future completes
(`as_completed`), flushed and synced, so an interrupted sweep loses at most the tasks that were
running; the same command again skips the rows already there (resume). A task whose FMU reports
an error (FmuError, or any exception raised in the task) gets a row with status `error` and the
message; a task that lost its worker more often than the scheduler allows
(`distributed.scheduler.allowed-failures`, 3) is reported as lost, has no row, and is run by the
next resume. Then DIR/summary.json (per scale, kind and mode: count, median, 5 % and 95 % of the
reduction (15) and of Exp. 3's e_l2 (14), the errors) and DIR/sweep.png (the reduction per scale
and mode, the paper's value marked) are written from all rows of the file.

Without `--scheduler` a `dask.distributed.LocalCluster` runs on this machine: one single-threaded
worker process per core (`--workers`). With it, the tasks go to that cluster; every worker needs
the same FMU paths (a shared or identical checkout), `dlpm_cosim` importable (the project's
.venv) and the coupling-table cache (README, "Robustness sweeps").

The motion runs use the paper's controller, without the feedforward `reproduce` learns by ILC
(that learning runs on the in-process loop at the typical realism): their tracking error during
the move is the force ripple's µm, which eq. (15) subtracts with Exp. 1.
"""
import argparse
import csv
import json
import math
import operator
import os
import pathlib
import re
import sys
import time

import numpy as np

from . import analysis, artefacts, experiments, master

KINDS = ("standstill", "motion")
# The columns of results.csv, in order. Lengths in nm; wall_s in s; the tracking columns are the
# largest over the task's three experiments and over x, y and z of the rigid-body tracking error
# q̂ - r during the capture (RMS and peak).
COLUMNS = ("seed", "scale", "kind", "mode", "exp1_nm", "exp2_nm", "exp3_nm", "reduction_pct",
           "tracking_rms_nm", "tracking_peak_nm", "status", "error", "wall_s", "worker")
NUMERIC = ("exp1_nm", "exp2_nm", "exp3_nm", "reduction_pct", "tracking_rms_nm", "tracking_peak_nm", "wall_s")
# What identifies a task: a row with these values is that task's result.
KEY = ("scale", "seed", "kind", "mode")
# The paper's reduction (15), %, per kind and mode (Tables II and III).
PAPER_REDUCTION = {kind: {int(m.removeprefix("mode")): v[3] for m, v in modes.items()}
                   for kind, modes in experiments.PAPER.items()}
# Dask's retries of a task whose function raised (not an FMU error: those are rows); a worker's
# death is the scheduler's `allowed-failures`.
RETRIES = 2


def fmt(v):
    """A value as results.csv holds it: floats by repr (round-trips bit for bit), None empty."""
    if v is None:
        return ""
    if isinstance(v, float):
        return repr(v)
    return str(v)


def task_key(scale, seed, kind, mode):
    """The identity of a task as the strings of results.csv (scale as repr of its float)."""
    return (repr(float(scale)), str(int(seed)), str(kind), str(int(mode)))


EXPS = ("exp1", "exp2", "exp3")
# a modal choice for checking which controller parameters the experiments set (not their values)
ANY_CHOICE = {"x_m": 0.0, "y_m": 0.0, "amplifier": 1, "frequency_hz": 1.0}


def run_task(plant_fmu, controller_fmu, kind, mode, choice, seed, scale, settle_s, capture_s,
             resettle_s=experiments.RESETTLE_S, exps=EXPS, realism=True):
    """One task, in a worker: the experiments `exps` (default Exp. 1-3; the reduction needs all
    three) of (kind, mode) at `seed` and realism scale `scale`; `realism` as
    `experiments.plant_realism` (True: the typical one; a plant config file: e.g. the calibrated one).
    Returns its row (a dict of COLUMNS). A pure function of its arguments. As in `reproduce`, the
    three share the first `settle_s - resettle_s` of their settling (Exp. 1's settings, one FMU
    state) and settle `resettle_s` with their own, when the controller's `dist_amp` and `ff_oa`
    are tunable (0 < resettle_s < settle_s; else each from rest)."""
    import socket

    t0 = time.perf_counter()
    row = dict(seed=int(seed), scale=float(scale), kind=kind, mode=int(mode), status="ok", error=None)
    e, rms, peak = {}, [], []
    def setup(exp):
        plant, ctrl = experiments.scenario(kind, choice, exp, realism, settle_s, capture_s, seed=int(seed))
        plant["realism_scale"] = float(scale)
        return plant, ctrl

    try:
        start = None
        if 0.0 < resettle_s < settle_s and {"dist_amp", "ff_oa"} <= master.tunables(controller_fmu):
            plant, ctrl = setup("exp1")
            r = master.run(None, settle_s - resettle_s, plant_params=plant, controller_params=ctrl,
                           plant=plant_fmu, controller=controller_fmu, save_state=True)
            if r.error is not None:
                raise r.error
            start = r.snapshot
        for exp in exps:
            plant, ctrl = setup(exp)
            r = master.run(None, settle_s + capture_s, plant_params=plant, controller_params=ctrl,
                           plant=plant_fmu, controller=controller_fmu, start=start)
            if r.error is not None:
                raise r.error
            m = experiments.capture_metrics(r, settle_s)
            e[exp] = m["e_l2_nm"]
            if "rms_error_qhat_minus_r" in m:
                rms.append(max(m["rms_error_qhat_minus_r"][:3]) * 1e9)
                peak.append(max(m["peak_error_qhat_minus_r"][:3]) * 1e9)
    except Exception as exc:  # an FMU's error (or any other) is this task's result, not the sweep's end
        row.update(status="error", error=f"{type(exc).__name__}: {exc}".replace("\n", " ")[:500])
    for k in (1, 2, 3):
        row[f"exp{k}_nm"] = e.get(f"exp{k}")
    row["reduction_pct"] = (analysis.relative_reduction_pct(e["exp1"], e["exp2"], e["exp3"])
                            if len(e) == 3 else None)
    row["tracking_rms_nm"] = max(rms) if rms and row["status"] == "ok" else None
    row["tracking_peak_nm"] = max(peak) if peak and row["status"] == "ok" else None
    row["wall_s"] = time.perf_counter() - t0
    try:
        from distributed import get_worker

        row["worker"] = get_worker().address
    except (ImportError, ValueError):
        row["worker"] = socket.gethostname()
    return row


class Results:
    """DIR/results.csv: the rows already there (loaded at start; a last line cut off by a kill
    is dropped and the file rewritten without it) and each new row appended at once."""

    def __init__(self, path):
        self.path = pathlib.Path(path)
        self.rows = []
        if self.path.exists():
            text = self.path.read_text()
            lines = text.splitlines(keepends=True)
            cut = bool(lines) and not lines[-1].endswith("\n")
            if cut:
                lines = lines[:-1]  # a row whose write was cut off
            good = []
            for r in csv.DictReader(lines):
                if None in r.values() or r.get(None) or r.get("status") not in ("ok", "error"):
                    continue
                good.append(r)
            self.rows = good
            if cut or len(good) != max(len(lines) - 1, 0):
                self._rewrite()
        else:
            self._rewrite()

    def _rewrite(self):
        tmp = self.path.with_suffix(".tmp")
        with open(tmp, "w", newline="") as f:
            w = csv.DictWriter(f, COLUMNS)
            w.writeheader()
            w.writerows(self.rows)
        os.replace(tmp, self.path)

    def done(self):
        return {tuple(r[k] for k in KEY) for r in self.rows}

    def append(self, row):
        text = {k: fmt(row.get(k)) for k in COLUMNS}
        with open(self.path, "a", newline="") as f:
            csv.DictWriter(f, COLUMNS).writerow(text)
            f.flush()
            os.fsync(f.fileno())
        self.rows.append(text)


def _floats(rows, col):
    out = []
    for r in rows:
        try:
            v = float(r[col])
        except (TypeError, ValueError):
            continue
        if math.isfinite(v):
            out.append(v)
    return out


def _stats(values):
    if not values:
        return {"median": None, "p5": None, "p95": None}
    a = np.asarray(values)
    return {"median": float(np.median(a)), "p5": float(np.percentile(a, 5)), "p95": float(np.percentile(a, 95))}


def summary(rows):
    """Per (scale, kind, mode): the count of rows and of errors, the median, 5 % and 95 % of the
    reduction (15) and of Exp. 3's e_l2 over the rows without error, and the error messages."""
    groups = {}
    for r in rows:
        groups.setdefault((float(r["scale"]), r["kind"], int(r["mode"])), []).append(r)
    out = []
    for (scale, kind, mode), rs in sorted(groups.items()):
        ok = [r for r in rs if r["status"] == "ok"]
        errs = [r for r in rs if r["status"] != "ok"]
        out.append({"scale": scale, "kind": kind, "mode": mode, "count": len(ok), "errors": len(errs),
                    "reduction_pct": _stats(_floats(ok, "reduction_pct")),
                    "exp3_nm": _stats(_floats(ok, "exp3_nm")),
                    "paper_reduction_pct": PAPER_REDUCTION.get(kind, {}).get(mode),
                    "error_messages": sorted({f"seed {r['seed']}: {r['error']}" for r in errs})})
    return out


def figure(rows, path):
    """The reduction's distribution per scale and mode (box plots, every run a dot), one panel
    per kind, the paper's value of each mode a dashed line."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    kinds = [k for k in KINDS if any(r["kind"] == k for r in rows)]
    if not kinds:
        return None
    fig, axes = plt.subplots(1, len(kinds), figsize=(6.5 * len(kinds), 4.6), squeeze=False)
    for ax, kind in zip(axes[0], kinds):
        rs = [r for r in rows if r["kind"] == kind and r["status"] == "ok"]
        scales = sorted({float(r["scale"]) for r in rows if r["kind"] == kind})
        modes = sorted({int(r["mode"]) for r in rows if r["kind"] == kind})
        width = 0.8 / max(len(modes), 1)
        for j, m in enumerate(modes):
            colour = f"C{j}"
            pos, data = [], []
            for i, s in enumerate(scales):
                v = _floats([r for r in rs if int(r["mode"]) == m and float(r["scale"]) == s], "reduction_pct")
                if v:
                    pos.append(i + (j - (len(modes) - 1) / 2) * width)
                    data.append(v)
            for i, s in enumerate(scales):
                n_err = sum(1 for r in rows if r["kind"] == kind and int(r["mode"]) == m and float(r["scale"]) == s
                            and r["status"] != "ok")
                if n_err:
                    ax.text(i + (j - (len(modes) - 1) / 2) * width, 0.5 + 0.06 * j, f"mode {m}:\n{n_err} errors",
                            transform=ax.get_xaxis_transform(), ha="center", va="center", fontsize=8, color=colour)
            if data:
                ax.boxplot(data, positions=pos, widths=width * 0.8, showfliers=False, patch_artist=True,
                           boxprops=dict(facecolor=colour, alpha=0.35), medianprops=dict(color=colour, lw=2))
                for p, v in zip(pos, data):
                    jitter = np.linspace(-0.25, 0.25, len(v)) * width if len(v) > 1 else np.zeros(1)
                    ax.plot(p + jitter, v, ".", color=colour, ms=3, alpha=0.7)
            paper = PAPER_REDUCTION.get(kind, {}).get(m)
            ax.plot([], [], "s", color=colour, alpha=0.5, label=f"mode {m}")
            if paper is not None:
                ax.axhline(paper, color=colour, ls="--", lw=1, label=f"mode {m}, paper: {paper:.1f} %")
        ax.set_xticks(range(len(scales)), [f"{s:g}" for s in scales])
        ax.set_xlim(-0.6, len(scales) - 0.4)
        ax.set_xlabel("model-error scale k (realism_scale: every §3.7 magnitude × k)")
        ax.set_ylabel("reduction (15) of Exp. 3 against Exp. 2 [%]")
        n_all = sum(1 for r in rows if r["kind"] == kind)
        ax.set_title(f"{kind}: {n_all} tasks of Exp. 1-3, {n_all - len(rs)} with an error (no reduction)\n"
                     "box: quartiles, whiskers 1.5 IQR, dots: seeds", fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="lower left")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


_OPS = {">=": operator.ge, "<=": operator.le, ">": operator.gt, "<": operator.lt, "==": operator.eq,
        "!=": operator.ne}


def parse_require(expr):
    """`COLUMN OP NUMBER` (e.g. `reduction_pct>=85`), COLUMN numeric of results.csv."""
    m = re.fullmatch(r"\s*([a-z0-9_]+)\s*(>=|<=|==|!=|>|<)\s*([-+0-9.eE]+)\s*", expr)
    if not m or m.group(1) not in NUMERIC:
        raise ValueError(f"--require {expr!r}: expected COLUMN OP NUMBER with COLUMN one of "
                         f"{', '.join(NUMERIC)} and OP one of {', '.join(_OPS)} (e.g. reduction_pct>=85)")
    col, op, num = m.group(1), m.group(2), float(m.group(3))
    return col, op, num


def failing(rows, requirements):
    """The rows that do not meet every (column, op, number): an error row, or a missing value,
    fails every requirement."""
    bad = []
    for r in rows:
        for col, op, num in requirements:
            try:
                v = float(r[col])
            except (TypeError, ValueError):
                v = math.nan
            if r["status"] != "ok" or not math.isfinite(v) or not _OPS[op](v, num):
                bad.append((r, f"{col}{op}{num:g}", r[col] or r["status"]))
    return bad


def _hms(s):
    s = int(round(s))
    return f"{s // 3600}:{s // 60 % 60:02d}:{s % 60:02d}" if s >= 3600 else f"{s // 60}:{s % 60:02d}"


def run_sweep(out_dir, dlpm_bin, dist_dir=None, controller=None, plant=None, seeds=16, first_seed=1,
              scales=(1.0,), kinds=("standstill",), modes=(1, 2), scheduler=None, workers=None,
              settle_s=2.5, capture_s=6.0, client=None, progress=None, resettle_s=experiments.RESETTLE_S,
              exps=EXPS, realism=True):
    """Runs the tasks of the sweep that DIR/results.csv does not hold yet and writes the
    summary and the figure (of every row of the file). `scheduler`: a Dask scheduler's address;
    else `client` (a distributed.Client), else a LocalCluster of `workers` processes (default
    one per core). Returns (the rows of the tasks asked for, as strings of results.csv; the
    number of tasks lost to dead workers). `exps`: which of Exp. 1-3 each task runs (a controller
    of your own without the overactuation feedforward: exp1, exp2). `realism`: the plant's, as
    `run_task`'s (scaled by each task's scale). Before anything runs, a
    controller that lacks what these experiments need is refused with one ValueError naming all
    of it (`master.check_controller`)."""
    from distributed import Client, LocalCluster, as_completed
    from dask.base import tokenize

    say = progress or (lambda line: print(line, flush=True))
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    dist_dir = pathlib.Path(dist_dir) if dist_dir is not None else artefacts.dist_dir()
    plant_fmu = str(pathlib.Path(plant or dist_dir / "DLPMPlant.fmu").resolve())
    ctrl_fmu = str(pathlib.Path(controller or dist_dir / "DLPMController.fmu").resolve())
    for which, p in (("plant", plant_fmu), ("controller", ctrl_fmu)):
        if not pathlib.Path(p).is_file():
            raise FileNotFoundError(f"{which}: no FMU at {p} (`cargo xtask dist` writes dist/)")
    for kind in kinds:
        bad = [m for m in modes if m not in experiments.MODES[kind]]
        if bad:
            raise ValueError(f"{kind}: no mode {bad}; the modes are {experiments.MODES[kind]}")
    bad = [e for e in exps if e not in EXPS]
    if bad or not exps:
        raise ValueError(f"--exps: expected some of 1, 2, 3, got {list(exps)}")
    master.check_controller(ctrl_fmu, [experiments.scenario(kind, ANY_CHOICE, e, True, settle_s, capture_s)[1]
                                      for kind in kinds for e in exps])
    if any(not (math.isfinite(s) and s >= 0) for s in scales):
        raise ValueError(f"--scales: expected finite values >= 0, got {list(scales)}")
    # the settings a row depends on besides its key: a resume must not mix two of them
    settings = {"settle_s": settle_s, "capture_s": capture_s, "resettle_s": resettle_s, "plant": plant_fmu,
                "controller": ctrl_fmu}
    if tuple(exps) != EXPS:
        settings["exps"] = list(exps)
    if realism is not True:
        # the realism's magnitudes, not the file's path: a resume must not mix two realisms
        settings["realism"] = (json.loads(pathlib.Path(realism).read_text())
                               if isinstance(realism, (str, os.PathLike)) else realism)
    # and the modal choice (position and disturbance amplifier per mode; 20 s of CPU in `dlpm`),
    # kept with them: a resume uses the same, whatever `dlpm` has become
    sf = out / "sweep.json"
    choices = {}
    if sf.exists():
        old = json.loads(sf.read_text())
        choices = {int(m): c for m, c in old.pop("modal_choice", {}).items()}
        if old != settings:
            raise ValueError(f"{out} holds a sweep with other settings ({old}); give another --out, or delete it")
    if not all(m in choices for m in modes):
        choices = experiments.modal_choice(dlpm_bin)
        sf.write_text(json.dumps(dict(settings, modal_choice=choices), indent=2))
    results = Results(out / "results.csv")
    done = results.done()
    tasks = [(float(s), seed, kind, m) for s in scales for kind in kinds for m in modes
             for seed in range(first_seed, first_seed + seeds)]
    todo = [t for t in tasks if task_key(*t) not in done]
    say(f"sweep: {len(tasks)} tasks (scales {', '.join(f'{s:g}' for s in scales)} x {seeds} seeds from "
        f"{first_seed} x {', '.join(kinds)} x modes {', '.join(map(str, modes))}), each Exp. 1-3 of "
        f"{settle_s:g} s settling + {capture_s:g} s recording; {len(tasks) - len(todo)} already in "
        f"{results.path}, {len(todo)} to run")
    cluster = None
    own_client = client is None
    lost = 0
    if todo:
        # one BLAS thread per worker process: the workers are the parallelism (experiments.run_all)
        for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
            os.environ.setdefault(var, "1")
        if client is None:
            if scheduler:
                client = Client(scheduler)
                say(f"sweep: Dask scheduler {scheduler}, {len(client.scheduler_info()['workers'])} workers; "
                    f"dashboard {client.dashboard_link}")
            else:
                n = workers or os.cpu_count() or 1
                cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True)
                client = Client(cluster)
                say(f"sweep: LocalCluster of {n} single-threaded worker processes; Dask dashboard "
                    f"{client.dashboard_link}")
        try:
            futures = {}
            for t in todo:
                scale, seed, kind, m = t
                args = (plant_fmu, ctrl_fmu, kind, m, choices[m], seed, scale, settle_s, capture_s, resettle_s,
                        tuple(exps), realism)
                key = f"sweep-{kind}-mode{m}-scale{scale:g}-seed{seed}-{tokenize(*args)}"
                futures[client.submit(run_task, *args, key=key, retries=RETRIES, pure=True)] = t
            t0 = time.perf_counter()
            n_done = failed = 0
            for fut in as_completed(futures):
                t = futures[fut]
                try:
                    row = fut.result()
                except Exception as exc:  # the worker died more often than allowed, or the cluster went away
                    lost += 1
                    say(f"sweep: LOST scale {t[0]:g} seed {t[1]} {t[2]} mode {t[3]}: {type(exc).__name__}: {exc} "
                        "(no row; a rerun of this command runs it)")
                    continue
                finally:
                    fut.release()
                results.append(row)
                n_done += 1
                failed += row["status"] != "ok"
                el = time.perf_counter() - t0
                left = el / n_done * (len(todo) - n_done - lost)
                bar = "#" * int(30 * (n_done + lost) / len(todo))
                what = (f"ERROR {row['error'][:160]}" if row["status"] != "ok" else
                        f"reduction {row['reduction_pct']:.2f} %" if row["reduction_pct"] is not None else
                        ", ".join(f"{e} {row[e + '_nm']:.2f} nm" for e in exps))
                say(f"[{bar:<30}] {n_done}/{len(todo)} done, {failed} failed, {lost} lost, elapsed {_hms(el)}, "
                    f"left ~{_hms(left)} | scale {t[0]:g} seed {t[1]} {t[2]} mode {t[3]}: {what} "
                    f"({row['wall_s']:.1f} s on {row['worker']})")
        finally:
            if own_client:
                client.close()
            if cluster is not None:
                cluster.close()
    rows = results.rows
    s = summary(rows)
    (out / "summary.json").write_text(json.dumps(s, indent=2))
    fig = figure(rows, out / "sweep.png")
    for g in s:
        red, e3 = g["reduction_pct"], g["exp3_nm"]
        f = lambda v, p=2: "-" if v is None else f"{v:.{p}f}"
        say(f"  scale {g['scale']:g} {g['kind']} mode {g['mode']}: {g['count']} ok, {g['errors']} errors; reduction "
            f"median {f(red['median'])} % (5-95 %: {f(red['p5'])} .. {f(red['p95'])}); Exp. 3 e_l2 median "
            f"{f(e3['median'])} nm ({f(e3['p5'])} .. {f(e3['p95'])}); paper {g['paper_reduction_pct']} %")
    say(f"wrote {results.path}, {out / 'summary.json'}" + (f", {fig}" if fig else ""))
    asked = {task_key(*t) for t in tasks}
    return [r for r in rows if tuple(r[k] for k in KEY) in asked], lost


def parser(prog="python -m dlpm_cosim.sweep"):
    ap = argparse.ArgumentParser(prog=prog, description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=16, help="seeds per scale, kind and mode (default 16)")
    ap.add_argument("--first-seed", type=int, default=1, help="the first seed (default 1)")
    ap.add_argument("--scales", default="1", help="model-error scales, comma-separated (default 1)")
    ap.add_argument("--kinds", default="standstill", help="standstill and/or motion, comma-separated")
    ap.add_argument("--modes", default="1,2", help="flexible modes, comma-separated (default 1,2)")
    ap.add_argument("--controller", help="a controller FMU that keeps the interface (default: ours); it is refused, "
                                         "with everything it lacks named, when it lacks what --exps needs")
    ap.add_argument("--exps", default="1,2,3",
                    help="which of Exp. 1-3 each task runs, comma-separated (default 1,2,3; the reduction needs all "
                         "three; a controller without the overactuation feedforward ff_oa: 1,2)")
    ap.add_argument("--realism", choices=("calibrated", "typical"), default="calibrated",
                    help="the plant's model errors that the scales multiply (docs/design.md section 3.7): "
                         "calibrated (default, as reproduce; scales above 1.05 take the shear factor past 0 and are "
                         "refused) or typical")
    ap.add_argument("--calibration", default=None,
                    help="calibration.json of `calibrate` for --realism calibrated (default: the package's own)")
    ap.add_argument("--scheduler", help="address of a running Dask scheduler, e.g. tcp://HOST:8786")
    ap.add_argument("--workers", type=int, help="LocalCluster worker processes (default one per core)")
    ap.add_argument("--out", default="out/sweep", help="output folder (default out/sweep)")
    ap.add_argument("--settle", type=float, default=2.5, help="seconds each run settles (default 2.5)")
    ap.add_argument("--capture", type=float, default=6.0, help="seconds recorded per run (default 6)")
    ap.add_argument("--resettle", type=float, default=experiments.RESETTLE_S,
                    help="Exp. 1-3 of a task share their first SETTLE - RESETTLE s (one FMU state), then each "
                         "settles RESETTLE s with its own (default %(default)g; 0: each from rest)")
    ap.add_argument("--require", action="append", default=[],
                    help="COLUMN OP NUMBER every row must meet, e.g. reduction_pct>=85 (repeatable)")
    # given by `cargo xtask sweep`
    ap.add_argument("--dist", default=None, help=argparse.SUPPRESS)
    ap.add_argument("--dlpm", default=None, help=argparse.SUPPRESS)
    return ap


def main(argv=None, prog=None):
    a = (parser(prog) if prog else parser()).parse_args(argv)

    def words(text, what, conv=str):
        try:
            return tuple(conv(w) for w in text.split(",") if w.strip())
        except ValueError:
            raise SystemExit(f"--{what}: expected comma-separated values, got {text!r}")

    kinds = words(a.kinds, "kinds")
    for k in kinds:
        if k not in KINDS:
            raise SystemExit(f"--kinds: {k!r} is not one of {', '.join(KINDS)}")
    try:
        requirements = [parse_require(r) for r in a.require]
    except ValueError as e:
        raise SystemExit(str(e))
    from . import reproduce
    try:
        pathlib.Path(a.out).mkdir(parents=True, exist_ok=True)
        realism, calibration = reproduce.realism_of(a.realism, a.calibration, a.out)
    except (OSError, ValueError, KeyError) as e:
        print(f"sweep: error: --calibration: {e}", file=sys.stderr)
        return 2
    print(f"sweep: realism {a.realism}" + (f" ({calibration})" if calibration else ""))
    t0 = time.perf_counter()
    try:
        dlpm_bin = str(artefacts.dlpm_tool(a.dlpm))
        rows, lost = run_sweep(a.out, dlpm_bin, dist_dir=a.dist, controller=a.controller, seeds=a.seeds,
                               first_seed=a.first_seed, scales=words(a.scales, "scales", float), kinds=kinds,
                               modes=words(a.modes, "modes", int), scheduler=a.scheduler, workers=a.workers,
                               settle_s=a.settle, capture_s=a.capture, resettle_s=a.resettle,
                               exps=tuple(f"exp{e}" for e in words(a.exps, "exps", int)), realism=realism)
    except (ValueError, FileNotFoundError) as e:
        print(f"sweep: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"sweep: interrupted; the finished rows are in {a.out}/results.csv, the same command "
              "again runs the rest", file=sys.stderr)
        return 130
    print(f"wall time of the sweep: {time.perf_counter() - t0:.1f} s")
    status = 0
    if lost:
        print(f"sweep: {lost} tasks lost (their workers died); run the same command again to run them")
        status = 1
    if requirements:
        bad = failing(rows, requirements)
        if bad:
            print(f"sweep: {len(bad)} rows fail the requirements:")
            for r, req, v in bad:
                print(f"  scale {r['scale']} seed {r['seed']} {r['kind']} mode {r['mode']}: {req} not met ({v})")
            status = 1
        else:
            print(f"sweep: all {len(rows)} rows meet {', '.join(a.require)}")
    return status


if __name__ == "__main__":
    sys.exit(main())
