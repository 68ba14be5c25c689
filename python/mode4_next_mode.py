"""Standstill mode 4, Exp. 2 and 3, with S_f = [I_4 0] (the paper's, `nf_ctrl` 4) and with
mode 5 added (`nf_ctrl` 5), for the strongest disturbance amplifier and for the selective one
`reproduce` uses (`--max-leak`): the figures behind docs/results.md ("Mode 4 and the
uncontrolled mode 5"). With the strongest amplifier, the overactuation feedforward's
compensating currents drive the uncontrolled mode 5 (1107 Hz) near mode 4's 1050 Hz;
the selective amplifier, or controlling mode 5 too, removes that. 2 s captures (the runs of
`reproduce` record 6 s).

    .venv/bin/python python/mode4_next_mode.py dist target/release/dlpm [--nominal]
"""
import argparse

from dlpm_cosim import experiments


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("dist", help="folder with DLPMPlant.fmu and DLPMController.fmu")
    ap.add_argument("dlpm_bin", help="the dlpm tool (for the modal choice)")
    ap.add_argument("--nominal", action="store_true", help="realism off")
    ap.add_argument("--out", default="out/mode4", help="traces folder")
    a = ap.parse_args()
    orig = experiments.scenario
    for leak in (float("inf"), experiments.MAX_LEAK):
        experiments.MAX_LEAK, before = leak, experiments.MAX_LEAK
        c = experiments.modal_choice(a.dlpm_bin)[4]
        print(f"max leak {leak}: plate at ({c['x_m']}, {c['y_m']}) m, amplifier {c['amplifier']}, "
              f"{c['modal_force_per_a']:.3f} per A, predicted leak {c['leak_ratio']:.3f}")
        run(a, orig)
        experiments.MAX_LEAK = before


def run(a, orig):
    for nf in (4, 5):
        def scenario(*args, nf=nf, **kw):
            plant, ctrl = orig(*args, **kw)
            ctrl["nf_ctrl"] = nf
            return plant, ctrl
        experiments.scenario = scenario
        _, res = experiments.run_all(a.dist, a.dlpm_bin, a.out, realism=not a.nominal, kinds=("standstill",),
                                     modes=(4,), exps=("exp2", "exp3"), learn_trials=0, capture_s=2.0)
        e2, e3 = (res[f"standstill_mode4_{e}"]["e_l2_nm"] for e in ("exp2", "exp3"))
        print(f"nf_ctrl {nf}: Exp. 2 {e2:.2f} nm, Exp. 3 {e3:.2f} nm, "
              f"Exp. 3 / Exp. 2 {100 * e3 / e2:.1f} % (reduction of eq. (15) with Exp. 1 ≈ 0.14 nm)")
    experiments.scenario = orig


if __name__ == "__main__":
    main()
