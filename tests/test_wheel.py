"""The wheel as a user gets it: built by python/build_wheel.py from the FMUs and the tool this
test run has built, installed with pip into a fresh venv in a temporary folder, then run from
there with the repository off sys.path, no Rust on the PATH and none of the DLPM_* locations
this suite sets: `dlpm-cosim --help`, `dlpm-cosim simulate` (the plate levitates), `fmpy
simulate` on the DLPMSystem.fmu the package assembles into the cache directory, the `dlpm`
tool. The dependencies resolve from the package's ranges under the suite's pins (pip's cache
holds them after the .venv install)."""
import os
import pathlib
import re
import subprocess
import sys

import pytest

REPO = pathlib.Path(__file__).resolve().parent.parent


def _files(folder):
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*") if "__pycache__" not in p.parts)


@pytest.fixture(scope="module")
def installed(tmp_path_factory, dist_dir, dlpm_bin):
    tmp = tmp_path_factory.mktemp("wheel")
    build = [sys.executable, str(REPO / "python" / "build_wheel.py"), "--fmus", str(dist_dir),
             "--dlpm", str(dlpm_bin), "--out", str(tmp / "dist")]
    if os.environ.get("DLPM_TRACE_CSV_LIB"):
        build += ["--trace-csv", os.environ["DLPM_TRACE_CSV_LIB"]]
    if os.environ.get("DLPM_MASTER_LOOP_LIB"):
        build += ["--master-loop", os.environ["DLPM_MASTER_LOOP_LIB"]]
    out = subprocess.run(build, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    wheel = pathlib.Path(out.stdout.strip().splitlines()[-1])
    print(out.stderr)
    venv = tmp / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    pip = subprocess.run([str(venv / "bin" / "python"), "-m", "pip", "install", "--quiet", "--no-compile",
                          "--disable-pip-version-check", "-c", str(REPO / "tests" / "requirements.txt"),
                          str(wheel)], capture_output=True, text=True)
    assert pip.returncode == 0, pip.stderr
    env = {k: v for k, v in os.environ.items() if not k.startswith(("DLPM_", "PYTHON", "CARGO"))}
    env["PATH"] = os.pathsep.join([str(venv / "bin"), "/usr/bin", "/bin"])
    env["DLPM_CACHE_DIR"] = str(tmp / "cache")
    work = tmp / "work"
    work.mkdir()

    def run(*args, check=True):
        r = subprocess.run(list(args), cwd=work, env=env, capture_output=True, text=True)
        if check:
            assert r.returncode == 0, f"{args}: {r.stdout}\n{r.stderr}"
        return r

    site = pathlib.Path(run("python", "-c", "import dlpm_cosim, os; print(os.path.dirname(dlpm_cosim.__file__))")
                        .stdout.strip())
    return {"wheel": wheel, "run": run, "site": site, "tmp": tmp, "files": _files(site)}


def test_the_wheel_is_a_platform_wheel_with_the_fmus_and_the_tool(installed):
    wheel = installed["wheel"]
    # py3-none: no Python ABI; the platform from auditwheel (build_wheel.py)
    assert re.fullmatch(r"dlpm_cosim-0\.1\.0-py3-none-(manylinux_\d+_\d+|linux)_x86_64\.whl", wheel.name), wheel.name
    for f in ("data/DLPMPlant.fmu", "data/DLPMController.fmu", "data/dlpm", "data/fmi3/DLPMPlant.xml", "cli.py", "master.py"):
        assert f in installed["files"], f
    assert os.access(installed["site"] / "data" / "dlpm", os.X_OK)
    # the calibrated realism `reproduce` runs by default travels with the package when the checkout has it
    if (REPO / "python" / "dlpm_cosim" / "calibration.json").is_file():
        assert "calibration.json" in installed["files"]
    # the package imported is the installed one, not the checkout's
    assert REPO not in installed["site"].parents
    out = installed["run"]("python", "-c", "from dlpm_cosim import artefacts; print(artefacts.CHECKOUT)")
    assert out.stdout.strip() == "None"
    # a str, which every tool takes (libcosimpy refuses a PosixPath)
    out = installed["run"]("python", "-c", "import dlpm_cosim; print(type(dlpm_cosim.fmu_path('plant')).__name__)")
    assert out.stdout.strip() == "str"


def test_dlpm_cosim_help_lists_the_subcommands(installed):
    text = installed["run"]("dlpm-cosim", "--help").stdout
    for sub in ("simulate", "reproduce", "sweep", "calibrate", "fmu", "build-controller", "docs"):
        assert re.search(rf"^\s+{sub}\b", text, re.M), text
    for sub in ("reproduce", "sweep", "calibrate", "simulate", "build-controller"):
        assert installed["run"]("dlpm-cosim", sub, "--help").stdout.startswith(f"usage: dlpm-cosim {sub}")
    assert "Usage: dlpm" in installed["run"]("dlpm", "--help").stdout


def test_simulate_levitates_the_plate_from_the_installed_fmus(installed):
    out = installed["run"]("dlpm-cosim", "simulate").stdout
    print(out)
    m = re.search(r"t = ([\d.]+) s: air gap ([\d.]+) mm; pose x (\S+) mm, y (\S+) mm", out)
    assert m, out
    t, gap_mm, x_mm, y_mm = map(float, m.groups())
    assert t == pytest.approx(0.3)
    # hovering at the nominal 1 mm gap (it falls to the stator, gap 0, without control)
    assert gap_mm == pytest.approx(1.0, abs=0.01)
    assert x_mm == pytest.approx(0.0, abs=1e-3) and y_mm == pytest.approx(-20.0, abs=1e-3)


def test_fmpy_simulates_the_system_fmu_assembled_into_the_cache(installed):
    run, tmp = installed["run"], installed["tmp"]
    path = pathlib.Path(run("dlpm-cosim", "fmu", "system").stdout.strip())
    assert path.name == "DLPMSystem.fmu" and (tmp / "cache") in path.parents, path
    again = pathlib.Path(run("dlpm-cosim", "fmu", "system").stdout.strip())
    assert again == path
    run("fmpy", "simulate", str(path), "--stop-time", "0.3", "--step-size", "1e-4", "--output-interval", "1e-4",
        "--start-values", "plant.y0", "-0.02", "controller.y_ref", "-0.02",
        "--output-variables", "plant.gap", "--output-file", "system.csv")
    rows = (tmp / "work" / "system.csv").read_text().split()
    assert len(rows) == 1 + 3001
    t, gap = map(float, rows[-1].split(","))
    assert t == pytest.approx(0.3) and gap == pytest.approx(1e-3, abs=1e-5)
    # nothing was written into the installed package
    assert _files(installed["site"]) == installed["files"]


def test_the_fmi3_fmus_are_assembled_into_the_cache_and_validate(installed):
    run, tmp = installed["run"], installed["tmp"]
    for kind in ("plant", "controller"):
        path = pathlib.Path(run("dlpm-cosim", "fmu", kind, "--fmi", "3").stdout.strip())
        assert (tmp / "cache") in path.parents and path.suffix == ".fmu", path
        info = run("fmpy", "info", str(path)).stdout
        assert re.search(r"FMI Version\s+3\.0", info), info
        out = run("python", "-c", f"from fmpy.validation import validate_fmu; print(validate_fmu({str(path)!r}))")
        assert out.stdout.strip() == "[]", out.stdout
    # the plant alone through fmpy's FMI 3.0 path: free fall from the 1 mm gap for 10 ms
    plant = run("dlpm-cosim", "fmu", "plant", "--fmi", "3").stdout.strip()
    run("fmpy", "simulate", plant, "--stop-time", "0.01", "--step-size", "1e-4",
        "--output-variables", "gap", "--output-file", "plant3.csv")
    rows = (tmp / "work" / "plant3.csv").read_text().split()
    gap = float(rows[-1].split(",")[1])
    # g t^2 / 2 = 0.49 mm of fall from the 1 mm gap
    assert gap == pytest.approx(1e-3 - 0.5 * 9.80665 * 0.01**2, abs=2e-6), rows[-1]
    with pytest.raises(AssertionError):
        run("dlpm-cosim", "fmu", "system", "--fmi", "3")
    assert _files(installed["site"]) == installed["files"]


def _levitated(out):
    m = re.search(r"t = ([\d.]+) s: air gap ([\d.]+) mm; pose x (\S+) mm, y (\S+) mm, z (\S+) mm", out)
    assert m, out
    return tuple(map(float, m.groups()))


@pytest.fixture(scope="module")
def template(installed):
    """The template controller, copied out of the installed package's examples (where `dlpm-cosim
    docs` says they are) and built by `dlpm-cosim build-controller` in the working folder."""
    run, work = installed["run"], installed["tmp"] / "work"
    text = run("dlpm-cosim", "docs").stdout
    examples = pathlib.Path(re.search(r"^examples:\s+(\S+)", text, re.M).group(1))
    docs = pathlib.Path(re.search(r"^user docs:\s+(\S+)", text, re.M).group(1))
    assert installed["site"] in examples.parents and installed["site"] in docs.parents
    assert (docs / "README.md").is_file() and (docs / "guide.md").is_file()
    # the README's links lead to the docs beside it
    assert "](docs/" not in (docs / "README.md").read_text() and "](guide.md" in (docs / "README.md").read_text()
    script = work / "my_pd.py"
    script.write_text((examples / "my_controller" / "my_pd.py").read_text())
    fmu = pathlib.Path(run("dlpm-cosim", "build-controller", "my_pd.py").stdout.strip().splitlines()[-1])
    assert fmu == work / "MyPD.fmu" and fmu.is_file()
    return fmu


def test_the_template_controller_levitates_the_plate_under_the_realism_through_simulate(installed, template):
    out = installed["run"]("dlpm-cosim", "simulate", "--controller", str(template), "--realism").stdout
    print(out)
    t, gap_mm, x_mm, y_mm, z_mm = _levitated(out)
    # held in the metrology frame, which the realism shifts by 0.1 mm in x and y and 20 um in z
    # against the stator frame of the true pose q (as our controller holds it)
    assert t == pytest.approx(0.3) and gap_mm == pytest.approx(1.0, abs=0.03)
    assert x_mm == pytest.approx(0.1, abs=0.02) and y_mm == pytest.approx(-19.9, abs=0.02)
    # simulate sets x_ref and y_ref, which the template declares: nothing of ours is left out
    assert "does not declare" not in out


def test_the_template_controller_runs_in_master_run_from_the_wheel(installed, template):
    code = ("from dlpm_cosim import master\n"
            f"r = master.run(None, 0.2, plant_params={{'x0': 0.0, 'y0': -0.02, 'realism': True}},\n"
            f"               controller={str(template)!r}, controller_params={{'x_ref': 0.0, 'y_ref': -0.02}})\n"
            "print(r.error, r.skipped, float(r['gap'][-1][0]), [float(v) for v in r['qhat'][-1][:3]])\n")
    out = installed["run"]("python", "-c", code).stdout
    print(out)
    error, rest = out.split(" ", 1)
    assert error == "None"
    gap = float(re.search(r"\] (\S+) \[", rest).group(1))
    assert gap == pytest.approx(1e-3, abs=3e-5)
    qhat = [float(v) for v in re.search(r"\[([^\]]*)\]\s*$", rest).group(1).split(",")]
    # the estimate is where the template holds the plate: the reference, to well under a micrometre
    assert qhat[0] == pytest.approx(0.0, abs=1e-6) and qhat[1] == pytest.approx(-0.02, abs=1e-6)


def test_a_sweep_runs_the_template_and_refuses_what_it_lacks_in_one_message(installed, template):
    run, tmp = installed["run"], installed["tmp"]
    common = ["dlpm-cosim", "sweep", "--controller", str(template), "--seeds", "1", "--modes", "1",
              "--settle", "0.4", "--capture", "0.2", "--resettle", "0", "--workers", "1"]
    refused = run(*common, "--out", str(tmp / "sweep-refused"), check=False)
    print(refused.stdout, refused.stderr)
    assert refused.returncode == 2 and "Traceback" not in refused.stderr
    lines = [ln for ln in refused.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "lacks what this run needs: ff_oa=True" in lines[0], refused.stderr
    refused = run(*common, "--kinds", "motion", "--out", str(tmp / "sweep-refused"), check=False)
    assert refused.returncode == 2 and "ff_oa=True" in refused.stderr and "traj_dx=0.1" in refused.stderr
    # reproduce: the rigid-body baseline, Exp. 3's feedforward, the move and its learned feedforward
    # (under the default realism, the calibrated one the package ships)
    refused = run("dlpm-cosim", "reproduce", "--controller", str(template), "--out", str(tmp / "reproduce-refused"),
                  check=False)
    lines = [ln for ln in refused.stderr.splitlines() if ln.strip()]
    assert refused.returncode == 2 and len(lines) == 1 and "Traceback" not in refused.stderr, refused.stderr
    for lacking in ("commutation=1", "ff_oa=True", "traj_dx=0.1", "config="):
        assert lacking in lines[0], (lacking, lines[0])
    ok = run(*common, "--exps", "1,2", "--out", str(tmp / "sweep"))
    print(ok.stdout)
    rows = (tmp / "sweep" / "results.csv").read_text().splitlines()
    assert len(rows) == 2
    row = dict(zip(rows[0].split(","), rows[1].split(",")))
    # Exp. 2: the master's 0.3 A disturbance at the mode's resonance drives the plate well above Exp. 1
    assert row["status"] == "ok" and float(row["exp2_nm"]) > 10 * float(row["exp1_nm"]) > 0, row


def test_plant_only_runs_from_a_copy_outside_the_repository(installed):
    run, work = installed["run"], installed["tmp"] / "work"
    examples = pathlib.Path(re.search(r"^examples:\s+(\S+)", run("dlpm-cosim", "docs").stdout, re.M).group(1))
    (work / "plant_only.py").write_text((examples / "plant_only.py").read_text())
    out = {realism: run("python", "plant_only.py", "--time", "0.01", *(["--realism"] if realism else [])).stdout
           for realism in (False, True)}
    print(out[False], out[True])
    gain = {k: float(re.search(r"largest force per ampere (\S+) N/A", v).group(1)) for k, v in out.items()}
    mass = {k: float(re.search(r"measured mass (\S+) kg", v).group(1)) for k, v in out.items()}
    # the trials wait for the realism's amplifiers to settle: the force per ampere is the nominal
    # plant's but for the scattered magnets (a first step alone would read 0.70 of it)
    assert gain[True] == pytest.approx(gain[False], rel=0.01)
    assert mass[False] == pytest.approx(9.0622, abs=1e-4)
    assert mass[True] == pytest.approx(9.0822, abs=1e-3)  # and the realism's 20 g corner mass
    # the nominal plant hovers on the currents measured: under a nanometre in 10 ms
    drift = re.search(r"drift of the true pose q: x y z (\S+) (\S+) (\S+) nm", out[False])
    assert max(abs(float(v)) for v in drift.groups()) < 1.0


def test_fmpy_validate_passes_on_the_three_fmi2_fmus(installed):
    run = installed["run"]
    for kind in ("plant", "controller", "system"):
        path = run("dlpm-cosim", "fmu", kind).stdout.strip()
        out = run("fmpy", "validate", path, check=False)
        print(kind, out.stdout, out.stderr)
        assert out.returncode == 0 and out.stdout.strip() == "No problems found.", (kind, out.stdout, out.stderr)


def test_build_controller_refuses_a_script_that_does_not_keep_the_contract_in_one_line(installed, template):
    run, work = installed["run"], installed["tmp"] / "work"
    (work / "not_a_controller.py").write_text(
        "from pythonfmu import Fmi2Causality, Fmi2Slave, Real\n\n\n"
        "class NotAController(Fmi2Slave):\n"
        "    def __init__(self, **kwargs):\n"
        "        super().__init__(**kwargs)\n"
        "        self.a = 0.0\n"
        "        self.register_variable(Real('a', causality=Fmi2Causality.output))\n\n"
        "    def do_step(self, current_time, step_size):\n"
        "        return True\n")
    for script, says in (("not_a_controller.py", "not the DLPM controller interface"),
                         ("my_pd.py.missing", "No such file")):
        out = run("dlpm-cosim", "build-controller", script, check=False)
        lines = [ln for ln in out.stderr.splitlines() if ln.strip()]
        assert out.returncode == 2 and len(lines) == 1 and says in lines[0], out.stderr
