#!/usr/bin/env python3
"""Which way and how early closed-loop runs turn the wrist, against cms_offline's own 12 ms optimum.

    /usr/bin/python3 scripts/wrist_way.py [--config=configs/default.cfg] [--axis=4] [--early=1]
        [--late=4] [--apart=0.5] [--lead=0.05] [--window=2] YARDSTICK_DIR RUN.h5...

Each RUN.h5 is a run of `cms_gap_study --runs_dir` (VARIANT_REFERENCE_MODEL_PLANT.h5); its optimum is
YARDSTICK_DIR/REFERENCE_model_m1_hold10.h5 (`cms_offline --stage_steps=1 --end_hold=10`, as cms_gap_study
keeps it; a VARIANT with '_' in it is allowed: REFERENCE is the longest tail of the name that has an
optimum). A line per run: the tracking gap (the tracking part of eq. (12) of the run over the optimum's,
over the run's samples, as scripts/gap_against_optima.py), the share of the run's excess weighted output
error that falls in its first --window seconds, the axis' position at --early and --late seconds in the
run and in the optimum, and the way:
  other way   at --late seconds the run's axis is more than --apart (m or rad) from the optimum's
              (on the other side of zero, or short of the optimum's turn);
  early turn  otherwise, if at --early seconds the run's axis is further from zero than the
              optimum's by more than --lead (m or rad);
  as optimum  otherwise.
Axis 4 (A4, the wrist) is the axis whose two ways the controller's two plans mirror (docs/online.md,
"Two plans"). Exit 2 with a message on a missing optimum, one with fewer samples than its run, or a
run too short for --late.
"""
import argparse
import os
import sys

import h5py

from cms_config import read_config


def fail(message):
    print(f"wrist_way: {message}", file=sys.stderr)
    sys.exit(2)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--config", default="configs/default.cfg", help="the output weights w_y")
    parser.add_argument("--axis", type=int, default=4, help="the axis (0-based, of the 8)")
    parser.add_argument("--early", type=float, default=1.0, help="[s] time of the early position")
    parser.add_argument("--late", type=float, default=4.0, help="[s] time of the way's position")
    parser.add_argument("--apart", type=float, default=0.5, help="[m or rad] another way is this far apart")
    parser.add_argument("--lead", type=float, default=0.05, help="[m or rad] an early turn is ahead by more")
    parser.add_argument("--window", type=float, default=2.0, help="[s] the first seconds of the excess share")
    parser.add_argument("yardstick_dir")
    parser.add_argument("runs", nargs="+")
    args = parser.parse_args()
    w_y = read_config(args.config, ("w_y",), "wrist_way")["w_y"]
    if not 0 <= args.axis < 8:
        fail(f"--axis={args.axis}: expected 0..7")
    print("run,gap,excess_share_first_window,run_early,optimum_early,run_late,optimum_late,way")
    for path in args.runs:
        parts = os.path.basename(path)[:-3].split("_")
        if len(parts) < 4:
            fail(f"{path}: expected VARIANT_REFERENCE_MODEL_PLANT.h5")
        # The variant's name may hold '_' too (one_plan48): the reference is the longest tail with an optimum.
        model = parts[-2].lower()
        candidates = [os.path.join(args.yardstick_dir, f"{'_'.join(parts[i:-2])}_{model}_m1_hold10.h5")
                      for i in range(1, len(parts) - 2)]
        optimum_path = next((c for c in candidates if os.path.exists(c)), None)
        if optimum_path is None:
            fail(f"{path}: no optimum {candidates[0]}")
        with h5py.File(path, "r") as run, h5py.File(optimum_path, "r") as opt:
            n = len(run["time"])
            ts = float(run["time"][1] - run["time"][0])
            i_early, i_late, i_window = (int(round(t / ts)) for t in (args.early, args.late, args.window))
            if i_late >= n:
                fail(f"{path}: shorter than --late={args.late} s")
            if len(opt["time"]) < n:
                fail(f"{optimum_path}: {len(opt['time'])} samples, fewer than the run's {n}")
            e_run = ((run["y_model"][:n] - run["y_reference"][:n]) ** 2 * w_y**2).sum(1)
            e_opt = ((opt["y_model"][:n] - opt["y_reference"][:n]) ** 2 * w_y**2).sum(1)
            excess = e_run.sum() - e_opt.sum()
            share = (e_run[:i_window].sum() - e_opt[:i_window].sum()) / excess if excess != 0 else float("nan")
            q_run, q_opt = run["q"][:, args.axis], opt["q"][:, args.axis]
            if abs(q_run[i_late] - q_opt[i_late]) > args.apart:
                way = "other way"
            elif abs(q_run[i_early]) > abs(q_opt[i_early]) + args.lead:
                way = "early turn"
            else:
                way = "as optimum"
            print(f"{os.path.basename(path)},{e_run.sum() / e_opt.sum():.4f},{share:.2f},{q_run[i_early]:.3f},"
                  f"{q_opt[i_early]:.3f},{q_run[i_late]:.3f},{q_opt[i_late]:.3f},{way}")


if __name__ == "__main__":
    main()
