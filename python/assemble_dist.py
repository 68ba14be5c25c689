"""`cargo xtask dist` (after the two FMUs): the assembled system in fmpy's two packagings.

Writes DIST/dlpm.ssp (SSP 1.0: SystemStructure.ssd + both FMUs, `assemble.make_ssp`) and
DIST/DLPMSystem.fmu (fmpy container FMU of the pair, `assemble.make_container`, exposing the
outputs of `assemble.CONTAINER_OUTPUTS` and every parameter, `config` included, as
`plant.NAME` / `controller.NAME`), and, with
`--examples DIR`, DIR/dlpm.ssp (a hard link to the dist file where the file system allows,
else a copy: examples/dlpm.ssp is where examples/README.md points users). Prints what it wrote
and the time it took.

Usage: python python/assemble_dist.py DIST_DIR [--examples DIR]
"""
import argparse
import os
import pathlib
import shutil
import sys
import time

from dlpm_cosim import assemble


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("dist")
    ap.add_argument("--examples", help="also write DIR/dlpm.ssp")
    a = ap.parse_args()
    dist = pathlib.Path(a.dist)
    t0 = time.perf_counter()
    ssp = assemble.make_ssp(dist, dist / "dlpm.ssp")
    t1 = time.perf_counter()
    print(f"assemble_dist: wrote {ssp} ({t1 - t0:.1f} s)", file=sys.stderr)
    fmu = assemble.make_container(dist, dist / "DLPMSystem.fmu", **assemble.container_defaults(dist))
    t2 = time.perf_counter()
    print(f"assemble_dist: wrote {fmu} ({t2 - t1:.1f} s)", file=sys.stderr)
    if a.examples:
        ex = pathlib.Path(a.examples)
        ex.mkdir(parents=True, exist_ok=True)
        target = ex / "dlpm.ssp"
        target.unlink(missing_ok=True)
        try:
            os.link(ssp, target)
        except OSError:
            shutil.copyfile(ssp, target)
        print(f"assemble_dist: wrote {target}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
