"""`cargo xtask wheel` (after the release build), and the wheel test: the platform wheel of the
dlpm-cosim package with the built artefacts inside.

Copies the package (python/dlpm_cosim, pyproject.toml, README.md; the repository's docs/ and
examples/ into dlpm_cosim/docs/ and dlpm_cosim/examples/) into a build tree, puts the
two FMUs, the `dlpm` tool, `libtrace_csv.so` and `libmaster_loop.so` into its dlpm_cosim/data/, builds the wheel with
the pinned setuptools (pip, no build isolation: nothing unpinned is fetched), then tags it:
setuptools calls a package without extension modules pure (`py3-none-any`), but this one holds
x86_64 Linux executables, so the tag becomes `py3-none-<platform>` — no Python ABI (nothing
here is a Python extension; any CPython >= 3.11 loads it), the platform from `auditwheel show`:
the most widely installable manylinux tag its ELF files' glibc symbol versions allow, else
`linux_x86_64` with auditwheel's reason printed. The FMUs' own libraries sit inside the .fmu
zips, where auditwheel does not look; they are built by the same toolchain against the same C
library as the tool, so the tool's tag holds for them too (the wheel test runs them from a
fresh venv).

Usage: python python/build_wheel.py --fmus DIR --dlpm BIN [--trace-csv LIB] [--master-loop LIB] --out DIR
Prints the wheel's path, size and tag.
"""
import argparse
import pathlib
import re
import shutil
import subprocess
import sys
import tempfile
import zipfile

HERE = pathlib.Path(__file__).resolve().parent
FMUS = ("DLPMPlant.fmu", "DLPMController.fmu")


def _run(*args, **kw):
    return subprocess.run([sys.executable, *args], check=True, **kw)


def _manylinux_tag(wheel):
    """(the manylinux tag auditwheel finds the wheel consistent with, or None; its text)."""
    out = subprocess.run([sys.executable, "-m", "auditwheel", "show", str(wheel)],
                         capture_output=True, text=True)
    text = (out.stdout + out.stderr).strip()
    m = re.search(r'consistent\s+with\s+the\s+following\s+platform\s+tag:\s*"(manylinux_\d+_\d+_x86_64)"', text)
    return (m.group(1) if m and out.returncode == 0 else None), text


def _retag(wheel, platform):
    out = _run("-m", "wheel", "tags", "--platform-tag", platform, "--remove", str(wheel),
               capture_output=True, text=True)
    return wheel.parent / out.stdout.strip().splitlines()[-1]


def build(fmus, dlpm, trace_csv, out, master_loop=None):
    fmus, out = pathlib.Path(fmus), pathlib.Path(out)
    for name in FMUS + tuple(f"fmi3/{n}" for n in FMUS):
        if not (fmus / name).is_file():
            raise FileNotFoundError(f"no {name} in {fmus} (`cargo xtask dist` writes them)")
    with tempfile.TemporaryDirectory(prefix="dlpm-wheel-") as tmp:
        tree = pathlib.Path(tmp) / "src"
        shutil.copytree(HERE / "dlpm_cosim", tree / "dlpm_cosim",
                        ignore=shutil.ignore_patterns("__pycache__", "*.pyc", "data"))
        for f in ("pyproject.toml", "README.md"):
            shutil.copy2(HERE / f, tree / f)
        # what a user of the wheel reads and runs: the repository's docs (with its README) and
        # examples, found by `dlpm-cosim docs` (artefacts.docs_dir, examples_dir)
        shutil.copytree(HERE.parent / "docs", tree / "dlpm_cosim" / "docs")
        # beside the docs it links to: docs/x.md is x.md there
        readme = (HERE.parent / "README.md").read_text().replace("](docs/", "](")
        (tree / "dlpm_cosim" / "docs" / "README.md").write_text(readme)
        shutil.copytree(HERE.parent / "examples", tree / "dlpm_cosim" / "examples",
                        ignore=shutil.ignore_patterns("__pycache__", "*.pyc", "*.ssp", "*.fmu"))
        data = tree / "dlpm_cosim" / "data"
        data.mkdir()
        for name in FMUS:
            shutil.copy2(fmus / name, data / name)
        # the FMI 3.0 FMUs are the same libraries with another description: only the descriptions
        # are carried (artefacts.fmu_path(..., fmi=3) assembles the FMUs from them on first use)
        (data / "fmi3").mkdir()
        for name in FMUS:
            with zipfile.ZipFile(fmus / "fmi3" / name) as z:
                (data / "fmi3" / name.replace(".fmu", ".xml")).write_bytes(z.read("modelDescription.xml"))
        shutil.copy2(dlpm, data / "dlpm")
        (data / "dlpm").chmod(0o755)
        if trace_csv:
            shutil.copy2(trace_csv, data / "libtrace_csv.so")
        if master_loop:
            shutil.copy2(master_loop, data / "libmaster_loop.so")
        built = pathlib.Path(tmp) / "wheel"
        _run("-m", "pip", "wheel", "--quiet", "--disable-pip-version-check", "--no-deps",
             "--no-build-isolation", "--wheel-dir", str(built), str(tree))
        (wheel,) = built.glob("*.whl")
        wheel = _retag(wheel, "linux_x86_64")
        tag, why = _manylinux_tag(wheel)
        if tag:
            wheel = _retag(wheel, tag)
        else:
            print(f"build_wheel: no manylinux tag, kept linux_x86_64; auditwheel says:\n{why}", file=sys.stderr)
        out.mkdir(parents=True, exist_ok=True)
        for old in out.glob("dlpm_cosim-*.whl"):
            old.unlink()
        final = out / wheel.name
        shutil.move(wheel, final)
    return final


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--fmus", required=True, help="folder with DLPMPlant.fmu and DLPMController.fmu")
    ap.add_argument("--dlpm", required=True, help="the dlpm tool")
    ap.add_argument("--trace-csv", help="libtrace_csv.so (else the traces use the numpy formatter)")
    ap.add_argument("--master-loop", help="libmaster_loop.so (else master.run steps in Python)")
    ap.add_argument("--out", required=True, help="folder for the wheel (older dlpm_cosim wheels there are removed)")
    a = ap.parse_args(argv)
    wheel = build(a.fmus, a.dlpm, a.trace_csv, a.out, a.master_loop)
    tag = wheel.stem.split("-", 2)[2]
    print(f"build_wheel: wrote {wheel} ({wheel.stat().st_size / 1e6:.1f} MB, tag {tag})", file=sys.stderr)
    print(wheel)
    return 0


if __name__ == "__main__":
    sys.exit(main())
