#!/usr/bin/python3
"""gap_pareto: the online controller's gap to the best achievable motion against its step time.

    /usr/bin/python3 scripts/gap_pareto.py --out=PREFIX STUDY.csv [STUDY.csv ...]

Reads the CSV files of `cms_gap_study` (experiments/online/gap_study.cc; one row per variant, reference
and controller/plant pair) and, per pair, draws every variant as one point: its worst gap over the
references (online / best achievable tracking, the largest over the references the files hold for that
variant and pair) against its worst step-time p99 (preparation + feedback, the largest over the same
references). The variants on the Pareto front (no other variant both faster and closer) are joined and
named. Writes PREFIX.png, PREFIX.svg and PREFIX.md (the table behind the figure, the front marked). Only
variants measured on every reference of the pair are compared (a worst case over fewer references would
flatter them). Exit 2, with a message naming the file, on input it cannot read.
"""

import argparse
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

EXIT_BAD_INPUT = 2
RC = {
    "svg.hashsalt": "gap_pareto",  # fixed ids in SVG: the same input gives the same bytes
    "svg.fonttype": "path",
    "font.family": "DejaVu Sans",
    "font.size": 9,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "figure.dpi": 100,
    "savefig.dpi": 100,
}
NEEDED = ["variant", "reference", "model", "plant", "gap", "step_p99_ms", "feedback_p99_ms"]


def fail(message):
    print("gap_pareto: " + message, file=sys.stderr)
    sys.exit(EXIT_BAD_INPUT)


def read_rows(paths):
    rows = []
    for path in paths:
        try:
            with open(path, newline="") as f:
                reader = csv.DictReader(f)
                missing = [c for c in NEEDED if c not in (reader.fieldnames or [])]
                if missing:
                    fail(f"{path}: not a cms_gap_study file (missing columns {', '.join(missing)})")
                for line, row in enumerate(reader, start=2):
                    try:
                        row["gap"] = float(row["gap"])
                        row["step_p99_ms"] = float(row["step_p99_ms"])
                        row["feedback_p99_ms"] = float(row["feedback_p99_ms"])
                    except ValueError:
                        fail(f"{path}:{line}: a number expected in gap, step_p99_ms, feedback_p99_ms")
                    rows.append(row)
        except OSError as e:
            fail(f"{path}: {e.strerror}")
    if not rows:
        fail("no rows in " + ", ".join(paths))
    return rows


def worst_cases(rows):
    """{pair: {variant: (worst gap, worst step p99, worst feedback p99, references)}}"""
    pairs = {}
    for r in rows:
        pair = f"{r['model']}, {r['plant']} plant"
        pairs.setdefault(pair, {}).setdefault(r["variant"], {})[r["reference"]] = r
    out = {}
    for pair, variants in pairs.items():
        references = set()
        for by_reference in variants.values():
            references |= set(by_reference)
        out[pair] = {}
        for variant, by_reference in variants.items():
            if set(by_reference) != references:
                continue  # not measured everywhere: left out
            rs = by_reference.values()
            out[pair][variant] = (max(r["gap"] for r in rs), max(r["step_p99_ms"] for r in rs),
                                  max(r["feedback_p99_ms"] for r in rs), sorted(references))
    return out


def pareto_front(points):
    """Names of the points no other point dominates (lower or equal in both, lower in one)."""
    front = []
    for name, (gap, step, *_) in points.items():
        dominated = any((g <= gap and s <= step) and (g < gap or s < step)
                        for other, (g, s, *_) in points.items() if other != name)
        if not dominated:
            front.append(name)
    return sorted(front, key=lambda n: points[n][1])


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True, help="output prefix (PREFIX.png, .svg, .md)")
    parser.add_argument("csv", nargs="+", help="cms_gap_study CSV files")
    args = parser.parse_args()
    cases = worst_cases(read_rows(args.csv))
    plt.rcParams.update(RC)
    fig, axes = plt.subplots(1, len(cases), figsize=(5.2 * len(cases), 4.2), squeeze=False)
    lines = ["# Gap against step time", "",
             "Worst over the references of each variant: the gap (online / best achievable tracking) and the",
             "step time's p99 (preparation + feedback). Front: no other variant is both faster and closer.", ""]
    for ax, (pair, points) in zip(axes[0], sorted(cases.items())):
        if not points:
            continue
        front = pareto_front(points)
        references = next(iter(points.values()))[3]
        for name, (gap, step, *_) in sorted(points.items()):
            on_front = name in front
            ax.plot(step, gap, "o", color="tab:red" if on_front else "0.6", markersize=5 if on_front else 4)
            ax.annotate(name, (step, gap), textcoords="offset points", xytext=(4, 3), fontsize=7,
                        color="black" if on_front else "0.45")
        ax.plot([points[n][1] for n in front], [points[n][0] for n in front], "-", color="tab:red", lw=1)
        ax.axhline(1.10, color="tab:blue", lw=0.8, ls="--")
        ax.set_xscale("log")
        ax.set_xlabel("step time p99, worst reference [ms]")
        ax.set_ylabel("gap, worst reference")
        ax.set_title(f"{pair}: {len(references)} references")
        lines += [f"## {pair}", "", "References: " + ", ".join(references) + ".", "",
                  "| variant | worst gap | worst step p99 | worst feedback p99 | front |", "|---|---|---|---|---|"]
        for name, (gap, step, feedback, _) in sorted(points.items(), key=lambda kv: kv[1][1]):
            lines.append(f"| {name} | {gap:.3f} | {step:.2f} ms | {feedback:.3f} ms | "
                         f"{'yes' if name in front else ''} |")
        lines.append("")
    fig.tight_layout()
    fig.savefig(args.out + ".png", metadata={"Software": None})
    fig.savefig(args.out + ".svg", metadata={"Date": None, "Creator": None})
    with open(args.out + ".md", "w") as f:
        f.write("\n".join(lines))
    print(f"wrote {args.out}.png, .svg, .md")


if __name__ == "__main__":
    main()
