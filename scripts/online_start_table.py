#!/usr/bin/env python3
"""Markdown table of cms_offline --online_start solutions (docs/offline.md, "A second start").

  python3 scripts/online_start_table.py SOL.h5 ...

One row per file: the objective of eq. (11) from the first start and from the online run, their
ratio, the start kept, the first solve's wall time and the whole call's (both solves and the run);
then how many files kept the online start and the summed times.
"""
import os
import sys

import h5py


def main(paths):
    if not paths:
        sys.exit("usage: online_start_table.py SOL.h5 ...")
    rows = []
    for path in paths:
        with h5py.File(path, "r") as f:
            a = f.attrs
            if "objective_first_start" not in a:
                sys.exit(f"{path}: not written by cms_offline --online_start (no objective_first_start)")
            text = lambda key: a[key].decode() if isinstance(a[key], bytes) else str(a[key])
            rows.append((os.path.splitext(os.path.basename(path))[0], float(a["objective_first_start"]),
                         float(a["objective_online_start"]), text("status_first_start"),
                         text("status_online_start"), text("start"), float(a["wall_time_first_start"]), float(a["wall_time"])))
    print("| reference | objective, first start | objective, online start | online / first | kept | first solve [s] | whole call [s] |")
    print("|---|---|---|---|---|---|---|")
    for name, first, online, s1, s2, kept, wall_first, wall in rows:
        note = lambda v, s: f"{v:.6g}" + ("" if s == "solved" else f" ({s})")
        print(f"| {name} | {note(first, s1)} | {note(online, s2)} | {online / first:.3f} | {kept} | {wall_first:.1f} | {wall:.1f} |")
    better = [r for r in rows if r[5] == "online"]
    lower = [r for r in better if r[2] < 0.99 * r[1]]
    print(f"\nonline start kept on {len(better)} of {len(rows)}; at least 1 % lower on {len(lower)}; "
          f"first solves {sum(r[6] for r in rows):.0f} s, whole calls {sum(r[7] for r in rows):.0f} s")


if __name__ == "__main__":
    main(sys.argv[1:])
