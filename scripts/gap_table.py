#!/usr/bin/env python3
"""Markdown table of cms_gap_study results: one row per reference and controller/plant pair, one gap column
per (file, variant), and a last line counting the rows within --bound.

    /usr/bin/python3 scripts/gap_table.py [--bound=1.10] [--summary] [--gap=stage_cost_gap] A.csv [B.csv ...]

Each file's label is its name without .csv; with several variants in a file, LABEL:VARIANT. --summary
prints instead one row per column: the rows within 1.05, 1.10 and 1.20, the worst gap, the geometric
mean, the largest step p99, the largest command chatter (column command_chatter, where the files have
it) and the horizon. --gap=stage_cost_gap counts the whole stage cost of eq. (12) (tracking, state and
input) against the optimum's instead of the tracking part (docs/gap.md, "Tracking and washout").
"""
import math
import argparse
import csv
import os
import sys


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--bound", type=float, default=1.10, help="gap bound counted in the last line")
    parser.add_argument("--summary", action="store_true", help="one row per column instead of per reference")
    parser.add_argument("--gap", default="gap", choices=["gap", "stage_cost_gap"],
                        help="the column compared: the tracking part (gap) or the whole stage cost")
    parser.add_argument("files", nargs="+", help="cms_gap_study CSV files")
    args = parser.parse_args()
    columns, rows, order, p99, horizon, chatter = [], {}, [], {}, {}, {}
    for path in args.files:
        label = os.path.splitext(os.path.basename(path))[0]
        try:
            with open(path, newline="") as f:
                records = list(csv.DictReader(f))
        except OSError as e:
            sys.exit(f"gap_table.py: {path}: {e.strerror}")
        if records and "gap" not in records[0]:
            sys.exit(f"gap_table.py: {path}: no 'gap' column (not a cms_gap_study file)")
        if records and args.gap not in records[0]:
            sys.exit(f"gap_table.py: {path}: no '{args.gap}' column (written by an older cms_gap_study)")
        variants = sorted({r["variant"] for r in records})
        for r in records:
            column = label if len(variants) == 1 else f"{label}:{r['variant']}"
            if column not in columns:
                columns.append(column)
            key = (r["reference"], f"{r['model']} {r['plant']}")
            if key not in rows:
                rows[key] = {}
                order.append(key)
            rows[key][column] = float(r[args.gap])
            p99[column] = max(p99.get(column, 0.0), float(r["step_p99_ms"]))
            horizon[column] = r["horizon_s"]
            if r.get("command_chatter"):
                chatter[column] = max(chatter.get(column, 0.0), float(r["command_chatter"]))
    if args.summary:
        print("| column | horizon [s] | within 1.05 | within 1.10 | within 1.20 | worst | geometric mean | step p99 max [ms] "
              "| chatter max |")
        print("|---|---|---|---|---|---|---|---|---|")
        for c in columns:
            gaps = [rows[k][c] for k in order if c in rows[k]]
            n = len(gaps)
            counts = [sum(g <= b for g in gaps) for b in (1.05, 1.10, 1.20)]
            mean = math.exp(sum(math.log(g) for g in gaps) / n)
            print(f"| {c} | {horizon[c]} | " + " | ".join(f"{k} of {n}" for k in counts) +
                  f" | {max(gaps):.3f} | {mean:.4f} | {p99[c]:.2f} | " +
                  (f"{chatter[c]:.3f} |" if c in chatter else " |"))
        return
    print("| reference | pair | " + " | ".join(columns) + " |")
    print("|---|---|" + "---|" * len(columns))
    within = {c: 0 for c in columns}
    count = {c: 0 for c in columns}
    for key in order:
        cells = []
        for c in columns:
            g = rows[key].get(c)
            if g is None:
                cells.append("")
                continue
            count[c] += 1
            within[c] += g <= args.bound
            cells.append(f"{g:.3f}")
        print(f"| {key[0]} | {key[1]} | " + " | ".join(cells) + " |")
    print(f"| within {args.bound:g} | | " + " | ".join(f"{within[c]} of {count[c]}" for c in columns) + " |")


if __name__ == "__main__":
    main()
