#!/usr/bin/env python3
"""Markdown table of cms_gap_study results: one row per reference and controller/plant pair, one gap column
per (file, variant), and a last line counting the rows within --bound.

    /usr/bin/python3 scripts/gap_table.py [--bound=1.10] A.csv [B.csv ...]

Each file's label is its name without .csv; with several variants in a file, LABEL:VARIANT.
"""
import argparse
import csv
import os
import sys


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--bound", type=float, default=1.10, help="gap bound counted in the last line")
    parser.add_argument("files", nargs="+", help="cms_gap_study CSV files")
    args = parser.parse_args()
    columns, rows, order = [], {}, []
    for path in args.files:
        label = os.path.splitext(os.path.basename(path))[0]
        try:
            with open(path, newline="") as f:
                records = list(csv.DictReader(f))
        except OSError as e:
            sys.exit(f"gap_table.py: {path}: {e.strerror}")
        if records and "gap" not in records[0]:
            sys.exit(f"gap_table.py: {path}: no 'gap' column (not a cms_gap_study file)")
        variants = sorted({r["variant"] for r in records})
        for r in records:
            column = label if len(variants) == 1 else f"{label}:{r['variant']}"
            if column not in columns:
                columns.append(column)
            key = (r["reference"], f"{r['model']} {r['plant']}")
            if key not in rows:
                rows[key] = {}
                order.append(key)
            rows[key][column] = float(r["gap"])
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
