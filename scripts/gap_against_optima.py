#!/usr/bin/env python3
"""The gaps of closed-loop runs against the better of the 12 ms optima kept for their references.

    /usr/bin/python3 scripts/gap_against_optima.py [--config=configs/default.cfg] [--variant=default]
        RUNS_DIR YARDSTICK_DIR OUT.csv

RUNS_DIR holds the runs of `cms_gap_study --runs_dir` (VARIANT_REFERENCE_MODEL_PLANT.h5); YARDSTICK_DIR
the optima of `cms_gap_study --yardstick_dir` (REFERENCE_model_m1_hold10.h5 from cms_offline's start,
and ..._from_VARIANT_FINGERPRINT.h5 from closed-loop runs). For each run of --variant the optimum with
the lowest objective of eq. (11) among the converged ones is the yardstick (docs/gap.md, "Local
optima"), whatever run it came from. Over the run's own samples: gap, the tracking
part of eq. (12) (weighted output error of the model output) of the run over the optimum's;
stage_cost_gap, the whole stage cost (tracking, washout to x_neut, input); gap_own, the gap against
cms_offline's own optimum (the _m1_hold10.h5 file). The weights and x_neut are read from --config. A
line per set on stdout: the runs within 1.05 / 1.10 / 1.20, the worst gap and the geometric mean, and
every run beyond 1.10. The run's output is its model output at the plant's state (y_model); cms_gap_study
counts the plant's IMU aligned by its delays, the same on the ideal plant and within 0.002 of it on the
vibrating one (AM on the 55 maneuvers of docs/gap.md).
"""
import argparse
import csv
import glob
import math
import os
import sys

import h5py

from cms_config import read_config

CONVERGED = ("solved", "acceptable")


def costs(f, n, w):
    """Mean tracking part and mean stage cost of eq. (12) over the first n samples of a Trajectory file."""
    y, r = f["y_model"][:n], f["y_reference"][:n]
    q, v, u = f["q"][:n], f["v"][:n], f["u"][:n]
    tracking = ((y - r) ** 2 * w["w_y"] ** 2).sum(1).mean()
    washout = ((q - w["q_neutral"]) ** 2 * w["w_q"] ** 2).sum(1).mean() + (v ** 2 * w["w_v"] ** 2).sum(1).mean()
    return tracking, tracking + washout + (u ** 2 * w["w_u"] ** 2).sum(1).mean()


def status(f):
    s = f.attrs.get("status", b"")
    return s.decode() if isinstance(s, bytes) else str(s)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--config", default="configs/default.cfg", help="weights w_y, w_q, w_v, w_u and q_neutral")
    parser.add_argument("--variant", default="default", help="the runs' variant (file name prefix)")
    parser.add_argument("runs_dir")
    parser.add_argument("yardstick_dir")
    parser.add_argument("out_csv")
    args = parser.parse_args()
    w = read_config(args.config, ("w_y", "w_q", "w_v", "w_u", "q_neutral"), "gap_against_optima")
    prefix = args.variant + "_"
    rows = []
    for path in sorted(glob.glob(os.path.join(args.runs_dir, prefix + "*.h5"))):
        parts = os.path.basename(path)[len(prefix):-3].split("_")
        if len(parts) < 3:
            sys.exit(f"{path}: expected VARIANT_REFERENCE_MODEL_PLANT.h5")
        model, reference = parts[-2], "_".join(parts[:-2])
        stem = os.path.join(args.yardstick_dir, f"{reference}_{model.lower()}_m1_hold10")
        if not os.path.exists(stem + ".h5"):
            sys.exit(f"{path}: no optimum {stem}.h5 in {args.yardstick_dir}")
        best = None
        for candidate in glob.glob(stem + "*.h5"):
            with h5py.File(candidate, "r") as g:
                if status(g) not in CONVERGED:
                    continue
                objective = float(g.attrs["objective"])
            if best is None or objective < best[0]:
                best = (objective, candidate)
        if best is None:
            sys.exit(f"{path}: no converged optimum {stem}*.h5")
        with h5py.File(path, "r") as f:
            n = len(f["time"])
            tracking, stage = costs(f, n, w)
        with h5py.File(best[1], "r") as g:
            best_tracking, best_stage = costs(g, n, w)
        with h5py.File(stem + ".h5", "r") as g:
            own_tracking, _ = costs(g, n, w)
        rows.append({"reference": reference, "model": model, "gap": tracking / best_tracking,
                     "stage_cost_gap": stage / best_stage, "gap_own": tracking / own_tracking,
                     "optimum": os.path.basename(best[1])})
    if not rows:
        sys.exit(f"{args.runs_dir}: no runs {prefix}*.h5")
    with open(args.out_csv, "w", newline="") as out:
        writer = csv.DictWriter(out, fieldnames=list(rows[0].keys()))
        writer.writeheader()
        writer.writerows(rows)
    for model in sorted({r["model"] for r in rows}):
        gaps = [r["gap"] for r in rows if r["model"] == model]
        within = [sum(g <= b for g in gaps) for b in (1.05, 1.10, 1.20)]
        geo = math.exp(sum(math.log(g) for g in gaps) / len(gaps))
        print(f"{args.out_csv} {model}: {len(gaps)} runs, within 1.05 / 1.10 / 1.20: {within[0]} / {within[1]} / "
              f"{within[2]}, worst {max(gaps):.3f}, geometric mean {geo:.3f}")
        for r in rows:
            if r["model"] == model and r["gap"] > 1.10:
                print(f"  {r['reference']}: gap {r['gap']:.3f}, stage cost {r['stage_cost_gap']:.3f}, "
                      f"against cms_offline's own optimum {r['gap_own']:.3f}")


if __name__ == "__main__":
    main()
