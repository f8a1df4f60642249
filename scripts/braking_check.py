#!/usr/bin/env python3
"""Which trajectories the safety filter's braking bound would refuse (docs/online.md, "Safety").

    /usr/bin/python3 scripts/braking_check.py [--config=configs/default.cfg] A.h5 [B.h5 ...]

For each file with q, v, u over the 12 ms samples (a cms_offline solution with --stage_steps=1, or a
closed-loop run in cms_online's layout), every sample's command u_k is checked against the admissible
interval of the filter from (q_k, v_k): |u| <= u_max, |v+| <= v_max and the braking constraint, with two
braking bounds: the discrete stop of eq. (5) that the filter uses, and the continuous distance
v+^2 / (2 u_max). Prints per file the commands outside each (beyond --tolerance) and the largest excess
[m/s^2 or rad/s^2], then how many files have any. Offline solutions on stages of more than one
sample (stage_steps > 1) are skipped.
The limits and t_s are read from --config (the format of docs/model.md, "Config files").
"""
import argparse
import sys

import h5py
import numpy as np

from cms_config import read_config


def braking_velocity_discrete(d, u_max, ts):
    # The inverse of t_s v + D(v), D(v) = t_s sum_{j>=1} max(v - j t_s u_max, 0) (online/safety_filter.cc).
    d = np.maximum(d, 0.0)
    step = ts * u_max
    n = np.floor((np.sqrt(1.0 + 8.0 * d / (ts * step)) - 1.0) / 2.0)
    return np.min([d / (ts * (k + 1.0)) + step * k / 2.0 for k in (np.maximum(n - 1, 0), n, n + 1)], axis=0)


def braking_velocity_continuous(d, u_max, ts):
    # The inverse of t_s v + v^2 / (2 u_max).
    d = np.maximum(d, 0.0)
    return u_max * (-ts + np.sqrt(ts * ts + 2.0 * d / u_max))


def excess(q, v, u, limits, ts, braking_velocity):
    """Per sample and axis, how far u lies outside the admissible interval (<= 0: inside)."""
    q_min, q_max, v_max, u_max = limits
    v_hi = np.minimum(v_max, braking_velocity(q_max - q, u_max, ts))
    v_lo = np.maximum(-v_max, -braking_velocity(q - q_min, u_max, ts))
    a_hi = np.minimum(u_max, (v_hi - v) / ts)
    a_lo = np.maximum(-u_max, (v_lo - v) / ts)
    return np.maximum(u - a_hi, a_lo - u)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--config", default="configs/default.cfg", help="limits and sample_time")
    parser.add_argument("--tolerance", type=float, default=1e-6, help="excess counted [m/s^2 or rad/s^2]")
    parser.add_argument("files", nargs="+")
    args = parser.parse_args()
    config = read_config(args.config, ("sample_time", "q_min", "q_max", "v_max", "u_max"), "braking_check")
    ts = float(config["sample_time"][0])
    limits = (config["q_min"], config["q_max"], config["v_max"], config["u_max"])
    counts = {"discrete": 0, "continuous": 0}
    checked = 0
    for path in args.files:
        with h5py.File(path, "r") as f:
            if "stage_steps" in f.attrs and int(f.attrs["stage_steps"]) != 1:
                continue  # an offline solution on stages of m > 1 samples
            q, v, u = f["q"][:], f["v"][:], f["u"][:]
        n = min(len(q), len(u))
        q, v, u = q[:n], v[:n], u[:n]
        checked += 1
        line = [path]
        for name, bound in (("discrete", braking_velocity_discrete), ("continuous", braking_velocity_continuous)):
            e = excess(q, v, u, limits, ts, bound)
            refused = int((e > args.tolerance).any(axis=1).sum())
            counts[name] += refused > 0
            line.append(f"{name}: {refused} commands refused, largest excess {max(e.max(), 0.0):.3g}")
        print("  ".join(line))
    print(f"files with a refused command: discrete stop {counts['discrete']} of {checked}, "
          f"continuous distance {counts['continuous']} of {checked}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
