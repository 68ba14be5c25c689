"""Robustness sweeps on Dask (`dlpm_cosim.sweep`): a LocalCluster of 2 single-threaded workers
runs a tiny sweep (2 seeds x standstill modes 1, 2 at scale 1; 0.3 s settling + 0.2 s recording
per run) and writes its rows and summary; a worker killed mid-task, and a sweep killed and
resumed, give the same rows to the last digit; `--require` fails on a threshold not met; an
FMU's error is a row."""
import csv
import json
import os
import shutil
import signal
import subprocess
import sys
import time

import pytest

from dlpm_cosim import sweep

TINY = dict(seeds=2, first_seed=1, scales=(1.0,), kinds=("standstill",), modes=(1, 2), settle_s=0.3, capture_s=0.2)
CLI = ["--seeds", "2", "--scales", "1", "--kinds", "standstill", "--modes", "1,2", "--settle", "0.3", "--capture", "0.2",
       "--realism", "typical"]


@pytest.fixture(scope="module")
def client(tmp_path_factory):
    from distributed import Client, LocalCluster

    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    # the workers (and the ones their nannies restart) extract their FMUs into pytest's temporary
    # tree, not the system's: the worker the kill test SIGKILLs cannot remove its copy (≈ 100 MB)
    was = os.environ.get("TMPDIR")
    os.environ["TMPDIR"] = str(tmp_path_factory.mktemp("workers-tmp"))
    try:
        cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0")
    finally:
        if was is None:
            os.environ.pop("TMPDIR")
        else:
            os.environ["TMPDIR"] = was
    c = Client(cluster)
    yield c
    c.close()
    cluster.close()


def rows_of(path):
    """The rows of a results.csv without the columns that may differ between two runs of the
    same task (where and how long), sorted by task."""
    with open(path, newline="") as f:
        rows = [{k: v for k, v in r.items() if k not in ("wall_s", "worker")} for r in csv.DictReader(f)]
    return sorted(rows, key=lambda r: tuple(r[k] for k in sweep.KEY))


@pytest.fixture(scope="module")
def reference(client, tmp_path_factory, dlpm_bin, dist_dir):
    out = tmp_path_factory.mktemp("sweep_ref")
    rows, lost = sweep.run_sweep(out, dlpm_bin, dist_dir=dist_dir, client=client, **TINY)
    assert lost == 0
    return out


def same_settings(reference, out):
    """`out` as a fresh folder for the reference's command: its sweep.json (the settings and the
    modal choice, which `dlpm` takes 20 s of CPU to compute), no rows."""
    shutil.copy(reference / "sweep.json", out / "sweep.json")
    return out


def sweep_cmd(out, dlpm_bin, dist_dir, client, *extra):
    return [sys.executable, "-m", "dlpm_cosim.sweep", *CLI, "--out", str(out), "--dlpm", str(dlpm_bin),
            "--dist", str(dist_dir), "--scheduler", client.scheduler.address, *extra]


def test_a_local_cluster_writes_every_row_and_the_summary(reference):
    rows = rows_of(reference / "results.csv")
    assert [(r["seed"], r["mode"]) for r in rows] == [("1", "1"), ("1", "2"), ("2", "1"), ("2", "2")]
    for r in rows:
        assert r["status"] == "ok" and r["error"] == "" and r["kind"] == "standstill" and r["scale"] == "1.0"
        e1, e2, e3, red = (float(r[k]) for k in ("exp1_nm", "exp2_nm", "exp3_nm", "reduction_pct"))
        # the disturbance deforms the plate far above the noise; the feedforward takes most of it away
        assert e1 < 5 < e2 and e3 < e2 and 50 < red <= 100
        assert float(r["tracking_rms_nm"]) > 0 and float(r["tracking_peak_nm"]) >= float(r["tracking_rms_nm"])
    workers = {r["worker"] for r in csv.DictReader(open(reference / "results.csv"))}
    assert all(w.startswith("tcp://") for w in workers)
    s = json.loads((reference / "summary.json").read_text())
    assert [(g["scale"], g["kind"], g["mode"], g["count"], g["errors"]) for g in s] == [
        (1.0, "standstill", 1, 2, 0), (1.0, "standstill", 2, 2, 0)]
    for g in s:
        reds = sorted(float(r["reduction_pct"]) for r in rows if int(r["mode"]) == g["mode"])
        assert g["reduction_pct"]["median"] == pytest.approx(sum(reds) / 2, rel=1e-12)
        assert reds[0] <= g["reduction_pct"]["p5"] <= g["reduction_pct"]["p95"] <= reds[1]
        assert g["paper_reduction_pct"] == {1: 89.90, 2: 89.39}[g["mode"]]
    assert (reference / "sweep.png").stat().st_size > 10_000


def test_a_worker_killed_mid_task_loses_nothing_and_changes_no_number(reference, client, tmp_path, dlpm_bin,
                                                                      dist_dir):
    same_settings(reference, tmp_path)
    proc = subprocess.Popen(sweep_cmd(tmp_path, dlpm_bin, dist_dir, client), stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    killed = None
    t0 = time.monotonic()
    try:
        while killed is None and time.monotonic() - t0 < 120:
            busy = {w: ks for w, ks in client.processing().items() if ks}
            if busy:
                time.sleep(0.7)  # into the task's runs
                busy = {w: ks for w, ks in client.processing().items() if ks}
                if busy:
                    w = sorted(busy)[0]
                    pid = client.run(os.getpid, workers=[w])[w]
                    os.kill(pid, signal.SIGKILL)
                    killed = (w, list(busy[w]))
            time.sleep(0.05)
        out, _ = proc.communicate(timeout=300)
    finally:
        proc.kill()
    print(out)
    assert killed is not None, "no task was ever running"
    assert proc.returncode == 0, out
    assert rows_of(tmp_path / "results.csv") == rows_of(reference / "results.csv")
    # the killed worker's task was finished elsewhere
    done_on = {r["worker"] for r in csv.DictReader(open(tmp_path / "results.csv"))}
    assert killed[0] not in done_on or len(done_on) > 1


def test_an_interrupted_sweep_resumed_finishes_with_the_same_rows(reference, client, tmp_path, dlpm_bin, dist_dir):
    results = same_settings(reference, tmp_path) / "results.csv"
    proc = subprocess.Popen(sweep_cmd(tmp_path, dlpm_bin, dist_dir, client), stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    t0 = time.monotonic()
    try:
        while time.monotonic() - t0 < 120:
            if results.exists() and len(results.read_text().splitlines()) >= 2:
                break
            time.sleep(0.02)
        proc.send_signal(signal.SIGKILL)
        proc.communicate(timeout=30)
    finally:
        proc.kill()
    n = len(results.read_text().splitlines()) - 1
    assert 1 <= n < 4, f"{n} rows when the sweep was killed"
    # as if the kill had come in the middle of a row's write
    with open(results, "a") as f:
        f.write("2,1.0,standst")
    out = subprocess.run(sweep_cmd(tmp_path, dlpm_bin, dist_dir, client), capture_output=True, text=True, timeout=300)
    print(out.stdout, out.stderr)
    assert out.returncode == 0, out.stderr
    assert f"{n} already in" in out.stdout and f"{4 - n} to run" in out.stdout
    assert rows_of(results) == rows_of(reference / "results.csv")
    # and a third time: nothing to run
    again = subprocess.run(sweep_cmd(tmp_path, dlpm_bin, dist_dir, client), capture_output=True, text=True, timeout=120)
    assert "4 already in" in again.stdout and "0 to run" in again.stdout


def test_require_fails_on_a_threshold_not_met_and_names_the_rows(reference, dlpm_bin, dist_dir, capsys):
    args = CLI + ["--out", str(reference), "--dlpm", str(dlpm_bin), "--dist", str(dist_dir)]
    best = max(float(r["reduction_pct"]) for r in rows_of(reference / "results.csv"))
    # every task already done: no cluster is started, the rows are judged
    assert sweep.main(args + ["--require", f"reduction_pct>={best}"]) == 1
    out = capsys.readouterr().out
    assert "3 rows fail the requirements" in out and out.count("not met") == 3
    assert "scale 1.0 seed 1 standstill mode" in out
    assert sweep.main(args + ["--require", "reduction_pct>=50", "--require", "exp1_nm<5"]) == 0
    assert "all 4 rows meet" in capsys.readouterr().out
    with pytest.raises(SystemExit, match="COLUMN OP NUMBER"):
        sweep.main(args + ["--require", "reduction>=85"])


def test_an_fmu_error_is_a_row_and_the_sweep_goes_on(reference, client, tmp_path, dlpm_bin, dist_dir):
    # scale 40: the modulus error 40 x 3 % leaves no plate; the plant refuses it at initialisation
    same_settings(reference, tmp_path)
    rows, lost = sweep.run_sweep(tmp_path, dlpm_bin, dist_dir=dist_dir, client=client,
                                 **dict(TINY, seeds=1, scales=(40.0,), modes=(1,)))
    assert lost == 0 and len(rows) == 1
    r = rows[0]
    assert r["status"] == "error" and "FmuError" in r["error"] and "modulus_factor" in r["error"]
    assert r["reduction_pct"] == "" and r["exp1_nm"] == ""
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s[0]["errors"] == 1 and s[0]["count"] == 0 and "modulus_factor" in s[0]["error_messages"][0]


def test_the_calibrated_realism_is_the_default_recorded_and_scaled(reference, client, tmp_path, dlpm_bin, dist_dir):
    """Without --realism the tasks run the calibrated realism (the shipped calibration's plant
    config, recorded in sweep.json so that a resume cannot mix realisms); a scale that would take
    its shear factor past zero is a row with the plant's error naming it, not a crash."""
    from dlpm_cosim import calibrate

    cfg = json.loads(calibrate.SHIPPED.read_text())["plant_config"]
    settings = json.loads((reference / "sweep.json").read_text())
    (tmp_path / "sweep.json").write_text(json.dumps(dict(settings, realism=cfg)))
    cmd = [a for a in sweep_cmd(tmp_path, dlpm_bin, dist_dir, client, "--scales", "1,2", "--modes", "2",
                                "--seeds", "1")]
    cmd = cmd[:cmd.index("--realism")] + cmd[cmd.index("--realism") + 2:]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    print(out.stdout[-2000:], out.stderr[-2000:])
    assert out.returncode == 0 and "sweep: realism calibrated" in out.stdout
    with open(tmp_path / "results.csv", newline="") as f:
        rows = {r["scale"]: r for r in csv.DictReader(f)}
    assert rows["1.0"]["status"] == "ok"
    ref = {r["scale"]: r for r in rows_of(reference / "results.csv") if r["mode"] == "2" and r["seed"] == "1"}
    assert rows["1.0"]["exp2_nm"] != ref["1.0"]["exp2_nm"]  # not the typical realism's
    assert rows["2.0"]["status"] != "ok" and "magnet_shear_factor" in rows["2.0"]["error"]
