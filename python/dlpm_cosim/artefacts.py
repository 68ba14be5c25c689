"""Where the built artefacts are: the two FMUs, the assembled system (container FMU and SSP file),
the `dlpm` command-line tool, the trace formatter's library, and the cache directory.

Two ways to have them:
- installed from the wheel (`pip install dlpm_cosim-*.whl`, built by `cargo xtask wheel`): the
  package carries `DLPMPlant.fmu`, `DLPMController.fmu`, the `dlpm` tool and `libtrace_csv.so`
  in its `data/` folder. The container FMU and the SSP file each hold both FMUs again (70 MB
  each), so the wheel does not carry them: `fmu_path("system" | "ssp")` assembles them on first
  use into the cache directory (about 3 s), keyed by the two FMUs' contents, and reuses them
  after;
- a checkout of the repository (the editable install `cargo xtask test` makes in `.venv`): the
  repository's `dist/` (`cargo xtask dist`) and `target/` (the tool and the library).
`$DLPM_DIST` (a folder with the FMUs) and `$DLPM_BIN` (the tool) override both.

The cache directory is the one the FMUs and the tool keep their coupling tables in
(`dlpm::em::actuation::cache_dir`, whose rule this mirrors): `$DLPM_CACHE_DIR`, else
`$XDG_CACHE_HOME/dlpm`, else `~/.cache/dlpm`, else the system's temporary directory. Nothing is
ever written into the installed package.
"""
import hashlib
import os
import pathlib
import shutil
import sys
import tempfile
import zipfile

PACKAGE_DATA = pathlib.Path(__file__).resolve().parent / "data"
# the checkout this module is in, when it is in one (python/dlpm_cosim/ -> the repository)
_REPO = pathlib.Path(__file__).resolve().parents[2]
CHECKOUT = _REPO if (_REPO / "Cargo.toml").is_file() else None

FMU_FILES = {"plant": "DLPMPlant.fmu", "controller": "DLPMController.fmu",
             "system": "DLPMSystem.fmu", "ssp": "dlpm.ssp"}


def cache_dir():
    """The cache directory (module text); not created here."""
    def var(k):
        v = os.environ.get(k)
        return pathlib.Path(v) if v else None

    return (var("DLPM_CACHE_DIR") or (var("XDG_CACHE_HOME") and var("XDG_CACHE_HOME") / "dlpm")
            or (var("HOME") and var("HOME") / ".cache" / "dlpm")
            or pathlib.Path(tempfile.gettempdir()) / "dlpm-cache")


def dist_dir():
    """The folder the two FMUs are taken from: `$DLPM_DIST`, else the package's data (an installed
    wheel), else the checkout's dist/. FileNotFoundError naming what was looked at when none
    holds them."""
    looked = []
    for d in (os.environ.get("DLPM_DIST"), PACKAGE_DATA, CHECKOUT and CHECKOUT / "dist"):
        if not d:
            continue
        d = pathlib.Path(d)
        if all((d / FMU_FILES[k]).is_file() for k in ("plant", "controller")):
            return d
        looked.append(str(d))
    raise FileNotFoundError(
        f"the DLPM FMUs: {FMU_FILES['plant']} and {FMU_FILES['controller']} are not in "
        f"{' nor '.join(looked) or 'any folder'}; install the wheel (`pip install dlpm_cosim-*.whl`, built by `cargo xtask wheel`), "
        "or in a checkout run `cargo xtask dist`, or set DLPM_DIST to a folder with both")


def fmu_path(kind="plant", fmi=2):
    """The path (a `str`, what fmpy, libcosimpy and subprocess all take) of an FMU or of the assembled system: `kind` is "plant" (DLPMPlant.fmu), "controller"
    (DLPMController.fmu), "system" (DLPMSystem.fmu, the container FMU of the pair that
    `fmpy simulate` runs) or "ssp" (dlpm.ssp, SSP 1.0). The system and the SSP file are taken
    beside the FMUs when they are there (a checkout's dist/), else assembled from the FMUs into
    the cache directory on first use. `fmi`: 2 (FMI 2.0) or 3 (FMI 3.0, plant and controller
    only: the same libraries, `dist/fmi3/` in a checkout, else assembled into the cache from
    the FMI 2.0 FMU and the FMI 3.0 description the package carries)."""
    if kind not in FMU_FILES:
        raise ValueError(f"fmu_path: expected one of {', '.join(map(repr, FMU_FILES))}, got {kind!r}")
    if fmi not in (2, 3):
        raise ValueError(f"fmu_path: fmi: expected 2 or 3, got {fmi!r}")
    if fmi == 3 and kind not in ("plant", "controller"):
        raise ValueError(f"fmu_path: {kind!r} exists for FMI 2.0 only (assembled from the FMI 2.0 FMUs)")
    src = dist_dir()
    if fmi == 3:
        path = src / "fmi3" / FMU_FILES[kind]
        return str(path if path.is_file() else _fmi3(src, kind))
    path = src / FMU_FILES[kind]
    if kind in ("plant", "controller") or path.is_file():
        return str(path)
    return str(_assembled(src, kind))


def _shipped(name):
    """The package's copy of the repository's folder `name` (docs, examples: put in by the wheel's
    build), else the checkout's; None when neither is there."""
    for d in (pathlib.Path(__file__).resolve().parent / name, CHECKOUT and CHECKOUT / name):
        if d and d.is_dir():
            return d
    return None


def docs_dir():
    """The folder of the user docs (README.md, the user guide, the design reference): the
    installed package's copy, else the checkout's docs/. None when neither is there."""
    return _shipped("docs")


def examples_dir():
    """The folder of the examples (plant_only.py, my_controller/, ...): the installed package's
    copy, else the checkout's examples/. None when neither is there."""
    return _shipped("examples")


def _cached(group, name, sources, write):
    """`name` in the cache folder `group`/<key>, the key a hash of the files `sources`: built by
    `write(path)` when not there yet, written beside and then renamed, so that a reader in
    another process never sees half a file."""
    h = hashlib.sha256()
    for src in sources:
        with open(src, "rb") as f:
            for block in iter(lambda: f.read(1 << 20), b""):
                h.update(block)
    folder = cache_dir() / group / h.hexdigest()[:16]
    path = folder / name
    if path.is_file():
        return path
    folder.mkdir(parents=True, exist_ok=True)
    tmp = pathlib.Path(tempfile.mkdtemp(prefix=f".{name}-", dir=folder))
    try:
        part = tmp / name
        write(part)
        os.replace(part, path)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return path


def _fmi3(src, kind):
    """The FMI 3.0 FMU of `kind`, from the FMI 2.0 one in `src`: its library (which exports both
    ABIs) under binaries/x86_64-linux/, its resources, and the package's FMI 3.0 description
    (data/fmi3/, written from the same library when the wheel was built)."""
    name = FMU_FILES[kind]
    xml = PACKAGE_DATA / "fmi3" / name.replace(".fmu", ".xml")
    if not xml.is_file():
        raise FileNotFoundError(f"the FMI 3.0 {name}: not in {src / 'fmi3'}, and no description {xml} to "
                                "assemble it from (`cargo xtask dist` writes dist/fmi3/)")

    def write(part):
        with zipfile.ZipFile(src / name) as zin, zipfile.ZipFile(part, "w") as zout:
            zout.writestr("modelDescription.xml", xml.read_bytes(), zipfile.ZIP_DEFLATED)
            for info in zin.infolist():
                if info.filename == "modelDescription.xml":
                    continue
                target = info.filename.replace("binaries/linux64/", "binaries/x86_64-linux/", 1)
                # the coupling tables stay stored, as in the FMI 2.0 FMU
                zout.writestr(target, zin.read(info), info.compress_type)

    return _cached("fmi3", name, (xml, src / name), write)


def _assembled(src, kind):
    from . import assemble

    def write(part):
        if kind == "ssp":
            assemble.make_ssp(src, part)
        else:
            assemble.make_container(src, part, **assemble.container_defaults(src))

    return _cached("system", FMU_FILES[kind], [src / FMU_FILES[k] for k in ("plant", "controller")], write)


def dlpm_tool(dlpm_bin=None):
    """Path of the `dlpm` command-line tool: `dlpm_bin` when given, else `$DLPM_BIN`, else the
    package's own (an installed wheel), else `dlpm` on the PATH, else the checkout's
    `target/release/dlpm` or `target/debug/dlpm` (`cargo xtask dist` or `cargo xtask test` builds
    it). FileNotFoundError naming the places looked at when there is none."""
    candidates = [dlpm_bin, os.environ.get("DLPM_BIN"), PACKAGE_DATA / "dlpm", shutil.which("dlpm")]
    if CHECKOUT:
        candidates += [CHECKOUT / "target" / "release" / "dlpm", CHECKOUT / "target" / "debug" / "dlpm"]
    for c in candidates:
        if c and pathlib.Path(c).is_file():
            return pathlib.Path(c)
    where = f", not in {CHECKOUT / 'target'}/{{release,debug}}" if CHECKOUT else ""
    raise FileNotFoundError(f"the dlpm tool: not given, not $DLPM_BIN, not in {PACKAGE_DATA}, not on the "
                            f"PATH{where}; install the wheel, or build it with `cargo xtask dist`")


def tools(args, command):
    """(the FMUs' folder, the `dlpm` tool) of a command's hidden `--dist` and `--dlpm` (`dist_dir`,
    `dlpm_tool`), or None after printing `COMMAND: error: ...` (the command then exits 2)."""
    try:
        return args.dist or dist_dir(), dlpm_tool(args.dlpm)
    except FileNotFoundError as e:
        print(f"{command}: error: {e}", file=sys.stderr)
        return None


def _native_library(file, env):
    """Path of one of the package's own compiled libraries or None: `$env` (an error later if it is
    not there), else the package's data, else the checkout's `$CARGO_TARGET_DIR` or `target/`
    (release, then debug)."""
    given = os.environ.get(env)
    if given:
        return pathlib.Path(given)
    candidates = [PACKAGE_DATA / file]
    if CHECKOUT:
        target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR") or CHECKOUT / "target")
        candidates += [target / p / file for p in ("release", "debug")]
    return next((p for p in candidates if p.exists()), None)


def trace_csv_library():
    """Path of the trace formatter's library (`libtrace_csv.so`, csvfast.py) or None
    (`_native_library`, `$DLPM_TRACE_CSV_LIB`)."""
    return _native_library("libtrace_csv.so", "DLPM_TRACE_CSV_LIB")


def master_loop_library():
    """Path of the compiled master loop (`libmaster_loop.so`, crate master-loop, used by
    `master.run`) or None (`_native_library`, `$DLPM_MASTER_LOOP_LIB`)."""
    return _native_library("libmaster_loop.so", "DLPM_MASTER_LOOP_LIB")
