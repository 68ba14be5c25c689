"""How far two reproductions' tables are apart: the largest relative difference of Tables II and
III (e_l2 of Exp. 1-3 and the reduction), of the rigid-body baselines, of the identified
resonances and of the RMS tracking error q̂ - r, each with the entry it is at.

Usage: python python/compare_tables.py A/tables.json B/tables.json

E.g. the runs forked from one settling per position against every run from rest:
`cargo xtask reproduce --out out/forked` and `cargo xtask reproduce --resettle 0 --out out/rest`,
then `python python/compare_tables.py out/rest/tables.json out/forked/tables.json`.
"""
import json
import sys


def rel(a, b):
    return abs(b - a) / abs(a) if a else (0.0 if a == b else float("inf"))


def largest(pairs):
    """(relative difference, where, a, b) of the largest among `pairs` of (where, a, b)."""
    best = (0.0, None, None, None)
    for where, a, b in pairs:
        if a is None or b is None:
            continue
        d = rel(a, b)
        if d > best[0] or best[1] is None:
            best = (d, where, a, b)
    return best


def main(argv):
    if len(argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    a, b = (json.load(open(p)) for p in argv)
    groups = {
        "Tables II and III": [(f"{kind} {m} {k}", row[k], b[kind][m][k])
                              for kind in ("standstill", "motion") for m, row in a[kind].items()
                              for k in ("exp1_nm", "exp2_nm", "exp3_nm", "reduction_pct")],
        "rigid-body baselines": [(f"{kind} {m}", row["rigid_body_nm"], b["rigid_body_baseline"][kind][m]["rigid_body_nm"])
                                 for kind in ("standstill", "motion")
                                 for m, row in a["rigid_body_baseline"][kind].items()],
        "identified resonances": [(f"{kind} {m}", row["identified_frequency_hz"], b[kind][m]["identified_frequency_hz"])
                                  for kind in ("standstill", "motion") for m, row in a[kind].items()],
        "RMS tracking q̂ - r": [(f"{run} {'xyz'[i]}", x, y) for run, t in a["tracking"].items()
                               for i, (x, y) in enumerate(zip(t["rms_qhat_minus_r"][:3],
                                                              b["tracking"][run]["rms_qhat_minus_r"][:3]))],
    }
    for name, pairs in groups.items():
        d, where, x, y = largest(pairs)
        print(f"{name}: largest relative difference {d:.3g}" + (f" ({where}: {x:.6g} -> {y:.6g})" if where else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
