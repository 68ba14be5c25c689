"""No data lost: a run stopped by a real FMU error keeps every row up to the
error in its trace file and ends it with a line saying when and why it stopped; a complete run
says so with its row count."""
import gzip

import numpy as np

from dlpm_cosim import master

# A move of 150 mm at 2 m/s and 40 m/s²: the acceleration needs more than the amplifiers' 10 A,
# so the plant refuses the controller's currents after about 13 ms.
TOO_FAST = {"traj_dx": 0.15, "v_max": 2.0, "a_max": 40.0, "j_max": 4000.0, "s_max": 400000.0, "t_move": 0.0}


def read_trace(path):
    with gzip.open(path, "rt") as f:
        lines = f.read().splitlines()
    header, rows, last = lines[0].split(","), lines[1:-1], lines[-1]
    return header, np.array([[float(v) for v in r.split(",")] for r in rows]), last


def test_a_run_stopped_by_an_fmu_error_keeps_every_row_and_says_when_and_why(dist_dir, tmp_path):
    path = tmp_path / "trace.csv.gz"
    r = master.run(dist_dir, 0.1, controller_params=TOO_FAST, csv_path=path)
    assert r.error is not None and r.error.which == "plant"
    header, rows, last = read_trace(path)
    # Every communication point up to the error (9 significant digits in the file), none after it, the same as returned.
    assert len(rows) == len(r.t) > 10 and r.t[-1] == r.error.time
    assert rows[-1][0] == float(f"{r.t[-1]:.9g}"), (rows[-1][0], r.t[-1])
    assert header[0] == "t" and rows.shape[1] == len(header)
    # every recorded key the trace holds (master.CSV_DEFAULT), column by column
    written = 0
    for key, _, names in master.RECORDED:
        if names[0] in header:
            col = header.index(names[0])
            np.testing.assert_allclose(rows[:, col : col + len(names)], r[key], rtol=6e-9, atol=0)
            written += len(names)
    assert written == len(header) - 1
    assert last.startswith(f"# stopped at t = {r.error.time:.9g} s:"), last
    assert "`i[" in last and ("below its minimum -10 A" in last or "above its maximum 10 A" in last), last
    print(f"stopped at t = {r.error.time} s after {len(rows)} rows: {last}")


def test_a_complete_run_ends_its_trace_with_the_row_count(dist_dir, tmp_path):
    path = tmp_path / "trace.csv.gz"
    r = master.run(dist_dir, 0.005, csv_path=path)
    assert r.error is None
    _, rows, last = read_trace(path)
    assert len(rows) == len(r.t) == 51 and last.startswith("# complete: 51 rows,"), last


# Block-by-block writing of `master.TraceWriter` itself (before the run ends, capture window,
# stop while settling) is tested in tests/test_master_trace.py.
