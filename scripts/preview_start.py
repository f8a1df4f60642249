#!/usr/bin/env python3
"""Files for a first plan started on the offline optimum of the controller's preview (docs/gap.md,
"The first plan from the preview's optimum").

    /usr/bin/python3 scripts/preview_start.py reference RUN.h5 REF.h5 PREVIEW.h5 [--horizon_samples=720]
    /usr/bin/python3 scripts/preview_start.py warm_start OPTIMUM.h5 REF.h5 WARM.h5 [--horizon_samples=720]
        [--stage_steps=4]

`reference` writes the reference of a closed-loop run (its /y_reference, a Trajectory file of
cms_online or cms_gap_study --runs_dir) as a recording REF.h5, and its first horizon_samples + 1
samples, what the controller sees at sample 0 (720 samples of t_s = 12 ms: the default's 8.64 s), as
PREVIEW.h5. `warm_start` turns cms_offline's optimum of PREVIEW.h5 (12 ms stages) into a warm start for
cms_online --warm_start on REF.h5: the controller's stage time is stage_steps t_s (4: the default's
48 ms), so it keeps every stage_steps-th sample of the optimum, holds its state at the preview's end
after it (at rest, no input) and spans the whole of REF.h5, as cms_online asks of a warm start.
"""
import argparse
import sys

import h5py
import numpy as np


def reference(args):
    run = h5py.File(args.source, "r")
    if "y_reference" not in run or "time" not in run:
        sys.exit(f"preview_start: {args.source}: no /y_reference or /time (not a closed-loop run file)")
    y, time = run["y_reference"][:], run["time"][:]
    sample_time = float(run.attrs.get("sample_time", 0.012))
    for path, n in ((args.ref, len(time)), (args.preview, min(len(time), args.horizon_samples + 1))):
        with h5py.File(path, "w") as f:
            f["time"] = time[:n]
            f["specific_force"] = y[:n, :3]
            f["angular_velocity"] = y[:n, 3:]
            f.attrs["sample_time"] = sample_time


def warm_start(args):
    optimum = h5py.File(args.source, "r")
    if int(round(float(optimum.attrs.get("stage_steps", 0)))) != 1:
        sys.exit(f"preview_start: {args.source}: expected an optimum on 12 ms stages (cms_offline --stage_steps=1)")
    n = len(h5py.File(args.ref, "r")["time"])
    last = min(n, args.horizon_samples + 1, len(optimum["time"])) - 1
    rows = np.arange(0, n, args.stage_steps)
    src = np.minimum(rows, last)
    sample_time = float(optimum.attrs["sample_time"])
    with h5py.File(args.warm, "w") as f:
        f["time"] = rows * sample_time
        q, v = optimum["q"][:][src], optimum["v"][:][src]
        u = optimum["u"][:][src]
        v[rows > last] = 0.0
        u[rows > last] = 0.0
        f["q"], f["v"], f["u"] = q, v, u
        for key in ("y_model", "y_reference"):
            f[key] = optimum[key][:][src]
        for key, value in optimum.attrs.items():
            f.attrs[key] = value
        f.attrs["stage_steps"] = float(args.stage_steps)
        f.attrs["stage_time"] = args.stage_steps * sample_time


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    r = sub.add_parser("reference")
    r.add_argument("source")
    r.add_argument("ref")
    r.add_argument("preview")
    r.add_argument("--horizon_samples", type=int, default=720)
    w = sub.add_parser("warm_start")
    w.add_argument("source")
    w.add_argument("ref")
    w.add_argument("warm")
    w.add_argument("--horizon_samples", type=int, default=720)
    w.add_argument("--stage_steps", type=int, default=4)
    args = parser.parse_args()
    if args.horizon_samples < 1 or getattr(args, "stage_steps", 1) < 1:
        sys.exit("preview_start: --horizon_samples and --stage_steps must be >= 1")
    reference(args) if args.command == "reference" else warm_start(args)


if __name__ == "__main__":
    main()
