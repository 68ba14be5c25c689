"""The Python master's CSV traces (python/dlpm_cosim/master.py, csvfast.py): the fast formatter
gives the values %.9g gives, a complete run writes the capture window only, and a stopped run
keeps every row up to where it stopped (including the settling rows held in memory) and ends
the file with a line saying when and why."""
import gzip
import io

import numpy as np
import pytest

from dlpm_cosim import csvfast, master
from dlpm_cosim.csvfast import format_rows, format_rows_numpy


def parse(text):
    lines = text.splitlines()
    rows = [ln for ln in lines[1:] if not ln.startswith("#")]
    data = np.loadtxt(io.StringIO("\n".join(rows)), delimiter=",", ndmin=2) if rows else np.empty((0, 0))
    return lines[0].split(","), data, lines[-1]


def test_fast_formatter_parses_back_to_exactly_the_values_of_percent_9g():
    rng = np.random.default_rng(7)
    a = rng.normal(size=(400, 9)) * 10.0 ** rng.integers(-40, 40, size=(400, 9))
    a[::7, 3] = 0.0
    a[::5, 4] = -a[::5, 4]
    a[0, :] = [1.0, -1.0, 9.9999999951, 0.999999999, 1e-5, 123456789.0, 1e290, -1e-290, 1e-3]
    back = np.loadtxt(io.BytesIO(format_rows(a)), delimiter=",", ndmin=2)
    want = np.array([[float(f"{x:.9g}") for x in row] for row in a])
    assert back.shape == a.shape
    assert np.array_equal(back, want)


def test_the_rust_formatter_is_loaded_and_writes_the_bytes_of_the_numpy_one():
    # `cargo xtask test` names the library it built (DLPM_TRACE_CSV_LIB); the two formatters
    # must agree byte for byte: on levitation-scale values, signed zeros, magnitudes over the
    # whole range they handle, and the roundings next to powers of ten.
    assert csvfast.BACKEND.startswith("rust"), csvfast.BACKEND
    rng = np.random.default_rng(11)
    wide = rng.uniform(-1, 1, size=(3000, 7)) * 10.0 ** rng.uniform(-285, 285, size=(3000, 7))
    trace_like = 7.8e-3 + rng.normal(size=(3000, 63)) * 1e-9
    trace_like[::3, 5] = 0.0
    trace_like[::4, 6] = -0.0
    edges = np.array([10.0**k * (1 - f) for k in range(-289, 290) for f in (0, 1e-9, 4.9e-9, 5e-9, 5.1e-9, 5e-10)])
    for a in (wide, trace_like, edges.reshape(-1, 6), -edges.reshape(-1, 6)):
        rust, numpy = format_rows(a), format_rows_numpy(a)
        assert rust is not None and rust == numpy
    assert format_rows(np.empty((0, 3))) == b""


def test_fast_formatter_declines_what_it_cannot_write_and_the_writer_falls_back(tmp_path):
    assert format_rows(np.array([[1.0, np.nan]])) is None
    assert format_rows(np.array([[1e-300]])) is None
    times = np.arange(3) * 1e-4
    table = np.array([[1.0], [np.inf], [np.nan]])
    w = master.TraceWriter(tmp_path / "x.csv", np.array([0]), ["v"])
    w.close(times, table, 3)
    text = (tmp_path / "x.csv").read_text()
    assert text.splitlines()[1:4] == ["0,1", "0.0001,inf", "0.0002,nan"]


def synthetic(n, width=3):
    times = np.arange(n) * 1e-4
    table = np.arange(n * width, dtype=float).reshape(n, width) * 1e-3 + 1.0
    return times, table


def write(path, n_written, first_row, stopped=None, flush=20, n=200):
    times, table = synthetic(n)
    w = master.TraceWriter(path, np.array([0, 2]), ["a", "c"], first_row=first_row, flush_every=flush)
    for k in range(1, n_written + 1):
        w.rows_done(times, table, k)
    w.close(times, table, n_written, stopped)
    return times, table


def test_a_complete_trace_holds_only_the_rows_from_the_capture_on(tmp_path):
    path = tmp_path / "t.csv.gz"
    times, table = write(path, 200, first_row=50)
    header, data, last = parse(gzip.open(path, "rt").read())
    assert header == ["t", "a", "c"]
    assert np.allclose(data[:, 0], times[50:200]) and np.allclose(data[:, 1:], table[50:200][:, [0, 2]])
    assert last == "# complete: 150 rows, t = 0.005 .. 0.0199 s"


def test_a_run_stopped_while_settling_keeps_its_settling_rows_and_says_why(tmp_path):
    path = tmp_path / "t.csv"
    times, table = write(path, 37, first_row=50, stopped=(0.0036, "plant: fmi2DoStep returned Error"))
    _, data, last = parse(path.read_text())
    assert np.allclose(data[:, 0], times[:37])
    assert last == "# stopped at t = 0.0036 s: plant: fmi2DoStep returned Error"


def test_a_run_stopped_during_the_capture_keeps_every_row_up_to_the_error(tmp_path):
    path = tmp_path / "t.csv"
    times, table = write(path, 133, first_row=50, stopped=(0.0132, "why"))
    _, data, last = parse(path.read_text())
    # capture blocks were written as the run went: the file starts at the capture
    assert np.allclose(data[:, 0], times[50:133]) and np.allclose(data[:, 1:], table[50:133][:, [0, 2]])
    assert last.startswith("# stopped at t = 0.0132 s")


class Stop(Exception):
    pass


def test_master_run_interrupted_by_an_exception_keeps_its_rows_in_the_trace(dist_dir, tmp_path):
    # the master itself stops (here: its progress callback, called every 1000 steps, raises)
    # 0.1 s into a run that would record from 0.15 s on: the rows up to there are in the file,
    # with the reason
    path = tmp_path / "run.csv.gz"

    def progress(k, n):
        if k >= 500:
            raise Stop()

    with pytest.raises(Stop):
        master.run(dist_dir, 0.2, csv_path=path, csv_from=0.15, progress=progress)
    header, data, last = parse(gzip.open(path, "rt").read())
    assert header[:3] == ["t", "y[1]", "y[2]"] and "i[1]" not in header and len(header) == 63
    assert len(data) == 1001 and np.allclose(data[:, 0], np.arange(1001) * 1e-4)
    assert last == "# stopped at t = 0.1 s: interrupted (exception in the master)"
    # and the same run to the end: capture only, the plate levitates (gap ~1 mm)
    r = master.run(dist_dir, 0.12, csv_path=path, csv_from=0.1, csv_columns=master.CSV_DEFAULT + ("i",))
    assert r.error is None and abs(r["gap"][-1, 0] - 1e-3) < 5e-6
    header, data, last = parse(gzip.open(path, "rt").read())
    assert len(header) == 103 and len(data) == 201 and np.allclose(data[:, 0], r.t[1000:])
    gap = header.index("gap")
    assert np.allclose(data[:, gap], r["gap"][1000:, 0], rtol=1e-8, atol=0)
    assert last == "# complete: 201 rows, t = 0.1 .. 0.12 s"


def test_an_fmu_error_during_set_up_is_reported_as_the_runs_error_with_the_fmus_message(dist_dir, tmp_path):
    path = tmp_path / "run.csv"
    r = master.run(dist_dir, 0.01, controller_params={"config": str(tmp_path / "missing.toml")}, csv_path=path)
    assert isinstance(r.error, master.FmuError) and r.error.which == "controller"
    assert "fmi2ExitInitializationMode" in str(r.error) and "missing.toml" in str(r.error)
    text = path.read_text()
    assert text.splitlines()[-1].startswith("# stopped at t = 0 s: controller: fmi2ExitInitializationMode returned Error")
    assert len(r.t) == 0
