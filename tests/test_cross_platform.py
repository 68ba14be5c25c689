"""The FMUs' win64 and aarch64-linux binaries, run on this x86_64 Linux machine: the win64 DLLs
under wine, the aarch64 shared objects under qemu-user, each driven by `xtask/cross/replay.c`
(cross-compiled for the same platform) on the reference inputs of `fmu-plant/reference/` and
`fmu-controller/reference/`, both FMI versions (FMI 2.0 has no aarch64 platform name).

Checked for each binary: `fmi2GetVersion`/`fmi3GetVersion`; the resource URI (FMI 2.0) or path
(FMI 3.0) of a folder with a space, as a Windows importer hands it over (`file:///Z:/...%20...`,
`Z:\\...`), found: the shipped coupling tables are loaded, none built in the cache; the outputs
against the reference results; an FMU state saved mid-run and restored at the end gives the
same outputs again; a failed step returns the error status with the model's reason, and the
instance then refuses stepping. The tolerance is the reference's own (`reference.TOL_BY_UNIT`,
2.8 decades or more above a one-ulp change): the same Rust code, but another libm (the DLLs
take some math functions from msvcrt.dll) and, on aarch64, other SIMD paths round the last
bits otherwise. The win64 plant gives the reference bit for bit, and must (`BIT_FOR_BIT`).
docs/platforms.md.

`cargo xtask test` builds the FMUs (DLPM_CROSS_DIST) and passes this folder's C sources
(DLPM_CROSS_SCRIPTS); where it could not set up the cross toolchain it says why in
DLPM_CROSS_SKIPPED and these tests are skipped with that reason.
"""
import os
import pathlib
import shutil
import struct
import subprocess
import zipfile

import numpy as np
import pytest
from fmpy import read_model_description

from dlpm_cosim import reference

MODELS = ("DLPMPlant", "DLPMController")
# (target, FMI version, folder under binaries/, library suffix)
BINARIES = [("win64", 2, "win64", "dll"), ("win64", 3, "x86_64-windows", "dll"),
            ("aarch64-linux", 3, "aarch64-linux", "so")]
# The state is saved here and restored after the last step.
STATE_AT = 500
# The failing instance: (its start values, the others and the inputs at their defaults; the
# step size; words of the error message). The plant at y = -10 mm: the nominal switching of the
# stator centre drives a coil copy outside the coupling tables; the controller refuses a step of
# a million samples.
FAIL = {"DLPMPlant": ({"y0": -0.01}, 1e-4, "coupling tables"),
        "DLPMController": ({}, 100.0, "controller samples")}
# The binaries that give the reference bit for bit here; the others stay within its tolerance.
# The win64 DLLs take sin, cos, exp, log, tan and atan2 from msvcrt.dll (mingw-w64's choice):
# wine's, on Windows Microsoft's, which round some arguments otherwise than glibc. The
# controller's disturbance and observer call them every sample (first difference at 27 ms,
# at most 7.8e-13 N, 1.3e-15 m kg^0.5: 3 decades inside the tolerance); the plant on this
# scenario is unaffected, and stays so here (wine 8.0 of Debian 12).
BIT_FOR_BIT = {("win64", "DLPMPlant")}
WINE = "/usr/lib/wine/wine64"  # Debian's wine64 package keeps it off PATH
QEMU_SYSROOT = "/usr/aarch64-linux-gnu"  # libc6-dev-arm64-cross: the target's ld.so and libc
RUN_TIMEOUT_S = 900

SKIPPED = os.environ.get("DLPM_CROSS_SKIPPED")
pytestmark = pytest.mark.skipif(bool(SKIPPED) or not os.environ.get("DLPM_CROSS_DIST"),
                                reason=f"no cross-platform FMUs: {SKIPPED or 'DLPM_CROSS_DIST unset'}")


def hexbits(x):
    return format(struct.unpack("<Q", struct.pack("<d", float(x)))[0], "016x")


def unhex(s):
    return struct.unpack("<d", struct.pack("<Q", int(s, 16)))[0]


@pytest.fixture(scope="module")
def cross_dist():
    return pathlib.Path(os.environ["DLPM_CROSS_DIST"])


@pytest.fixture(scope="module")
def runners(tmp_path_factory):
    """Per target: the command prefix running the replay driver, and a function turning a host
    path into the path the driver and the FMU see."""
    src = pathlib.Path(os.environ.get("DLPM_CROSS_SCRIPTS", pathlib.Path(__file__).parent.parent / "xtask/cross"))
    d = tmp_path_factory.mktemp("cross-drivers")
    cc = lambda *a: subprocess.run(list(a), check=True, capture_output=True, text=True)
    cc("x86_64-w64-mingw32-gcc", "-O2", "-o", str(d / "replay.exe"), str(src / "replay.c"))
    # wine 8.0's bcryptprimitives.dll lacks ProcessPrng, which Rust's std imports: a stub
    # beside the driver (never in the FMU; Windows 10 and later have the function)
    cc("x86_64-w64-mingw32-gcc", "-shared", "-O2", "-o", str(d / "bcryptprimitives.dll"),
       str(src / "processprng.c"), "-lbcrypt")
    cc("aarch64-linux-gnu-gcc", "-O2", "-o", str(d / "replay-aarch64"), str(src / "replay.c"), "-ldl")
    prefix = tmp_path_factory.mktemp("wineprefix")
    wine_env = dict(os.environ, WINEPREFIX=str(prefix), WINEDEBUG="-all",
                    WINEDLLOVERRIDES="bcryptprimitives=n,b;mscoree,mshtml=")
    winpath = lambda p: "Z:" + str(p).replace("/", "\\")
    return {
        "win64": ([WINE, str(d / "replay.exe")], winpath, wine_env),
        "aarch64-linux": (["qemu-aarch64", "-L", QEMU_SYSROOT, str(d / "replay-aarch64")], str, dict(os.environ)),
    }


class Plan:
    """The replay plan of one FMU's description and the reference scenario, and the reading of
    the driver's output back into the reference's columns."""

    def __init__(self, fmu, fmi, model, repo):
        self.fmi = fmi
        self.md = read_model_description(str(fmu))
        self.sc, self.in_names, self.inputs, self.out_names, self.t_ref, self.ref = reference.load(repo, model)
        self.var = {v.name: v for v in self.md.modelVariables}
        self.ins, cols = self.entries(self.in_names)
        assert cols == list(range(len(self.in_names))), "inputs must be whole arrays, in order"
        self.outs, self.out_cols = self.entries(self.out_names)

    def base(self, name):
        """(variable, element index) of a reference column: FMI 3.0 arrays by their name."""
        if self.fmi == 3 and "[" in name and name not in self.var:
            b, k = name[:-1].split("[")
            return self.var[b], int(k) - 1
        return self.var[name], 0

    def size(self, v):
        return int(v.dimensions[0].start) if getattr(v, "dimensions", None) else 1

    def entries(self, names):
        """The driver's entries (type letter, reference, count: an FMI 3.0 array whole) for the
        columns `names`, and where each column is in the values the entries read."""
        out, at, cols = [], {}, []
        for n in names:
            v, k = self.base(n)
            if v.name not in at:
                at[v.name] = sum(c for _, _, c in out)
                out.append((self.letter(v), v.valueReference, self.size(v)))
            cols.append(at[v.name] + k)
        return out, cols

    @staticmethod
    def letter(v):
        return {"Real": "r", "Float64": "r", "Integer": "i", "Int32": "i", "Boolean": "b"}[v.type]

    def value(self, name, x):
        v, _ = self.base(name)
        t = self.letter(v)
        return (t, v.valueReference, hexbits(x) if t == "r" else str(int(x)))

    def text(self, resource, fail):
        token = self.md.guid if self.fmi == 2 else self.md.instantiationToken
        n = int(round(self.sc["stop_time"] / self.sc["step_size"]))
        lines = [f"fmi {self.fmi}", f"token {token}", f"resource {resource}"]
        starts = [self.value(k, v) for k, v in self.sc["start_values"].items()]
        lines += [f"start {len(starts)}"] + [" ".join(map(str, s)) for s in starts]
        for key, ents in (("inputs", self.ins), ("outputs", self.outs)):
            lines += [f"{key} {len(ents)}"] + [f"{t} {vr} {c}" for t, vr, c in ents]
        int_col = [self.letter(self.base(nm)[0]) != "r" for nm in self.in_names]
        lines.append(f"steps {n} {hexbits(self.sc['step_size'])}")
        for row in self.inputs:
            lines.append(" ".join(str(int(x)) if i else hexbits(x) for x, i in zip(row, int_col)))
        lines.append(f"state_at {STATE_AT}")
        changed, h, _ = fail
        fails = [self.value(k, v) for k, v in changed.items()]
        lines += [f"fail {len(fails)} {hexbits(h)}"] + [" ".join(map(str, s)) for s in fails]
        return "\n".join(lines) + "\n"

    def outputs(self, row_lines):
        """The driver's rows as the reference's columns, every communication point."""
        int_col = [self.letter(self.base(nm)[0]) != "r" for nm in self.out_names]
        got = []
        for line in row_lines:
            vals = line.split()[2:]
            got.append([float(int(vals[c])) if i else unhex(vals[c]) for c, i in zip(self.out_cols, int_col)])
        return np.array(got)


def run_driver(cross_dist, runners, repo_root, tmp, target, fmi, platform, ext, model):
    """One binary's run: (plan, the driver's stdout lines, its stderr, the cache folder it was
    given)."""
    fmu = cross_dist / ("" if fmi == 2 else "fmi3") / f"{model}.fmu"
    # a space in the path: the URI carries it as %20, as Windows importers write it
    d = tmp / "unzipped FMU"
    with zipfile.ZipFile(fmu) as z:
        z.extractall(d)
    cmd, path, env = runners[target]
    lib = d / "binaries" / platform / f"{model}.{ext}"
    res = d / "resources"
    if fmi == 2:
        resource = "file:///" + path(res).lstrip("/").replace("\\", "/").replace(" ", "%20")
    else:
        resource = path(res) + ("\\" if target == "win64" else "/")
    plan = Plan(fmu, fmi, model, repo_root)
    plan_file = tmp / "plan.txt"
    plan_file.write_text(plan.text(resource, FAIL[model]))
    cache = tmp / "cache"
    env = dict(env, DLPM_CACHE_DIR=path(cache))
    p = subprocess.run(cmd + [path(lib), path(plan_file)], capture_output=True, text=True,
                       env=env, timeout=RUN_TIMEOUT_S)
    out = p.stdout.splitlines()
    assert p.returncode == 0 and out and out[-1] == "done", \
        f"{target} FMI {fmi} {model}: exit {p.returncode}\n{p.stdout[-2000:]}\n{p.stderr[-4000:]}"
    return plan, out, p.stderr, cache


CASES = [pytest.param(*b, m, id=f"{b[0]}-fmi{b[1]}-{m}") for b in BINARIES for m in MODELS]


# One test per binary, since its run (up to 30 s under qemu) serves every check: pytest-xdist
# would repeat a shared run in each worker.
@pytest.mark.parametrize("target,fmi,platform,ext,model", CASES)
def test_the_binary_replays_the_reference_restores_its_state_and_fails_cleanly(
        cross_dist, runners, repo_root, tmp_path, target, fmi, platform, ext, model):
    plan, out, log, cache = run_driver(cross_dist, runners, repo_root, tmp_path, target, fmi, platform, ext, model)
    assert out[0] == f"version {fmi}.0", out[0]
    # the tables came from the FMU's resources: nothing built in the cache
    assert not cache.exists() or not any(cache.iterdir()), (list(cache.iterdir()), log[-2000:])
    rows = [line for line in out if line.startswith("row ")]
    n = int(round(plan.sc["stop_time"] / plan.sc["step_size"]))
    assert len(rows) == n + 1
    thin = int(round(plan.sc["reference_interval"] / plan.sc["step_size"]))
    got = plan.outputs(rows)[::thin]
    # the units per output from the FMI 2.0 description (scalar names, as the reference's)
    units_from = cross_dist / f"{model}.fmu"
    rows_cmp, ok = reference.compare(units_from, plan.out_names, got, plan.ref, plan.t_ref)
    identical = np.array_equal(got, plan.ref)
    print(f"{target} FMI {fmi} {model}: bit-identical to the reference: {identical} "
          f"({np.sum(got != plan.ref)} of {got.size} values differ); "
          f"closest to the tolerance: {reference.worst(rows_cmp, 3)}")
    if (target, model) in BIT_FOR_BIT:
        assert identical, f"{target} {model} is not the reference bit for bit: {reference.worst(rows_cmp)}"
    assert ok, f"{target} {model} departs from its reference: {reference.worst(rows_cmp)}"
    # the state saved at t_500, restored after the last step: the same outputs again
    assert f"restore {STATE_AT} equal 0" in out, [line for line in out if line.startswith("restore")]
    # the failed step: fmi2Error and fmi3Error are both 3; the step after it is refused
    faillog = next(line for line in out if line.startswith("faillog "))
    assert "fail 3 3" in out, [line for line in out if line.startswith("fail")]
    assert FAIL[model][2] in faillog, faillog
    lastlog = next(line for line in out if line.startswith("lastlog "))
    assert "not allowed in state error" in lastlog, lastlog
