#!/usr/bin/python3
"""cms_report: figures and an index page for the project's HDF5 files (docs/cli.md, cms_report).

    /usr/bin/python3 scripts/cms_report.py --out=DIR FILE_OR_DIR [FILE_OR_DIR ...]

Reads any file of docs/formats.md and detects its kind from its datasets and attributes:
  recording        /time, /specific_force, /angular_velocity
  offline          a Trajectory without /y_measured and /timing (cms_offline)
  run              a Trajectory with /y_measured (cms_online, cms_robot_sim; /supervisor optional)
  live             a Trajectory with a /live group (cms_live's log)
A directory is a battery of closed-loop runs as `cms_table5 --runs_dir=DIR` writes it (one run per
signal and model, each with a `signal` attribute, and table5.json).

For each file it writes PNG and SVG figures into DIR: the six channels (reference, model output and, for
runs, the measurement raw and shifted back by the plant's delay), the usage of each axis's Table II
limits, and the RTI timing histograms against the sample-time budget. Across files that share a
reference it overlays online against offline (same model) and SM against AM. For a battery directory:
the grid of all runs and Table V beside the paper's values. DIR/index.html and DIR/index.md show them
with the numbers computed from the files. Exit 2, with a message naming the file, on input it cannot
read. The same input gives byte-identical figures.
"""

import argparse
import html
import json
import math
import os
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.lines  # noqa: E402
import matplotlib.ticker  # noqa: E402
import numpy as np  # noqa: E402

# Table II of the paper, as DefaultParameters() in core/parameters.cc sets them (the only copy in this
# script; tests/report/report_test.cc checks it against the C++ values through --print_limits).
TABLE_II = {
    "q_min": [0.200, -20.0, -2.050, -0.680, -3.016, -0.770, -3.016, 1.500],
    "q_max": [9.100, 20.0, -0.980, 1.450, 3.016, 0.770, 3.016, 1.600],
    "v_max": [1.470, 1.180, 0.975, 1.180, 1.300, 1.300, 2.053, 0.010],
    "u_max": [1.078, 1.676, 1.197, 2.189, 0.564, 1.625, 1.317, 0.100],
}
AXIS_NAMES = ["0 rail", "1 arm A1", "2 arm A2", "3 arm A3", "4 arm A4", "5 arm A5", "6 arm A6", "7 cabin rail"]
AXIS_UNITS = ["m", "rad", "rad", "rad", "rad", "rad", "rad", "m"]
CHANNELS = ["f_x", "f_y", "f_z", "omega_x", "omega_y", "omega_z"]
# Display units: specific force in m/s^2, angular velocity in deg/s (files hold rad/s).
CHANNEL_UNITS = ["m/s$^2$"] * 3 + ["deg/s"] * 3
CHANNEL_TEXT_UNITS = ["m/s^2"] * 3 + ["deg/s"] * 3
CHANNEL_SCALE = np.array([1.0, 1.0, 1.0, 180.0 / math.pi, 180.0 / math.pi, 180.0 / math.pi])
CHANNEL_LABELS = ["$f_x$", "$f_y$", "$f_z$", r"$\omega_x$", r"$\omega_y$", r"$\omega_z$"]
# The measurement shift of the paper's comparison (Sec. VII: 72 ms, the delay of Table IV's f_y, f_z and
# omega channels) for a run whose file has no `measurement_shift` attribute and whose plant is not
# `ideal` (an ideal plant has no delay: shift 0).
DEFAULT_MEASUREMENT_SHIFT = 0.072
DETAIL_WINDOW = 10.0  # [s] the zoomed view of a long file
DEFAULT_SAMPLE_TIME = 0.012  # the RTI budget per cycle when a file does not say (docs/model.md)
EXIT_BAD_INPUT = 2

COLORS = {"reference": "black", "model": "tab:blue", "measured": "0.65", "shifted": "tab:red",
          "SM": "tab:orange", "AM": "tab:green"}

RC = {
    "svg.hashsalt": "cms_report",  # fixed ids in SVG: the same input gives the same bytes
    "svg.fonttype": "path",
    "font.family": "DejaVu Sans",
    "font.size": 9,
    "axes.titlesize": 10,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "legend.fontsize": 8,
    "figure.dpi": 100,
    "savefig.dpi": 100,
    "path.simplify": True,
    "lines.linewidth": 1.0,
}


class InputFailure(Exception):
    """Bad input: the message names the file and what is wrong with it."""


# ---------------------------------------------------------------------------------------------- reading

def _attr(h5, name, default=None):
    if name not in h5.attrs:
        return default
    value = h5.attrs[name]
    if isinstance(value, bytes):
        return value.decode("utf-8", "replace")
    if isinstance(value, np.ndarray) and value.shape == ():
        value = value[()]
    if isinstance(value, np.generic):
        return value.item()
    return value


def _dataset(h5, path, name, shape_tail=None, optional=False):
    if name not in h5:
        if optional:
            return None
        raise InputFailure(f"{path}: dataset /{name} is missing")
    obj = h5[name]
    if not isinstance(obj, h5py.Dataset):
        raise InputFailure(f"{path}: /{name} is not a dataset")
    try:
        data = np.asarray(obj[()], dtype=float)
    except (TypeError, ValueError) as e:
        raise InputFailure(f"{path}: dataset /{name} is not numeric ({e})")
    if shape_tail is not None:
        if data.ndim != 1 + len(shape_tail) or tuple(data.shape[1:]) != tuple(shape_tail):
            raise InputFailure(f"{path}: dataset /{name} has shape {data.shape}, expected (n, "
                               f"{', '.join(map(str, shape_tail))})" if shape_tail else
                               f"{path}: dataset /{name} has shape {data.shape}, expected (n,)")
    return data


def read_file(path):
    """Returns a dict describing the file; raises InputFailure."""
    if not os.path.isfile(path):
        raise InputFailure(f"{path}: no such file")
    try:
        h5 = h5py.File(path, "r")
    except OSError as e:
        raise InputFailure(f"{path}: not a readable HDF5 file ({e})")
    with h5:
        attrs = {k: _attr(h5, k) for k in sorted(h5.attrs.keys())}
        if "specific_force" in h5 and "q" not in h5:
            t = _dataset(h5, path, "time", ())
            f = _dataset(h5, path, "specific_force", (3,))
            w = _dataset(h5, path, "angular_velocity", (3,))
            if not (len(f) == len(w) == len(t)):
                raise InputFailure(f"{path}: /specific_force, /angular_velocity and /time differ in length")
            return {"path": path, "kind": "recording", "attrs": attrs, "time": t,
                    "y_reference": np.hstack([f, w])}
        if "q" not in h5 or "y_reference" not in h5:
            raise InputFailure(f"{path}: neither a Recording (/time, /specific_force, /angular_velocity) nor "
                               "a Trajectory (/time, /q, /v, /u, /y_reference, /y_model), see docs/formats.md")
        d = {"path": path, "attrs": attrs}
        d["time"] = _dataset(h5, path, "time", ())
        n = len(d["time"])
        if n < 1:
            raise InputFailure(f"{path}: dataset /time is empty")
        for name, cols in (("q", 8), ("v", 8), ("u", 8), ("y_reference", 6), ("y_model", 6)):
            d[name] = _dataset(h5, path, name, (cols,))
        d["y_measured"] = _dataset(h5, path, "y_measured", (6,), optional=True)
        d["preparation"] = _dataset(h5, path, "timing/preparation", (), optional=True)
        d["feedback"] = _dataset(h5, path, "timing/feedback", (), optional=True)
        d["latency_answer"] = _dataset(h5, path, "live/latency_answer", (), optional=True)
        for name in ("q", "v", "u", "y_reference", "y_model", "y_measured", "preparation", "feedback",
                     "latency_answer"):
            if d[name] is not None and len(d[name]) != n:
                raise InputFailure(f"{path}: dataset /{name} has {len(d[name])} rows, /time has {n}")
        model = attrs.get("model")
        if model not in ("SM", "AM"):
            raise InputFailure(f"{path}: attribute model must be \"SM\" or \"AM\", got {model!r}")
        if "live" in h5:
            d["kind"] = "live"
        elif d["y_measured"] is not None:
            d["kind"] = "run"
        else:
            d["kind"] = "offline"
        d["model"] = model
        return d


def sample_spacing(d):
    t = d["time"]
    return float((t[-1] - t[0]) / (len(t) - 1)) if len(t) > 1 else float(d["attrs"].get("stage_time", 0.0))


def measurement_shift(d, override=None):
    """(shift in s, where it came from)."""
    if override is not None:
        return override, "--measurement_shift"
    if "measurement_shift" in d["attrs"]:
        return float(d["attrs"]["measurement_shift"]), "the file's measurement_shift attribute"
    if d["attrs"].get("plant") == "ideal":
        return 0.0, "ideal plant: no delay"
    return DEFAULT_MEASUREMENT_SHIFT, "the default: paper Sec. VII, Table IV plant"


def shifted(values, samples):
    """values(i + samples) at row i; rows past the end are NaN."""
    out = np.full_like(values, np.nan)
    if samples < len(values):
        out[: len(values) - samples] = values[samples:]
    return out


def rms(a):
    a = a[np.all(np.isfinite(a), axis=1)] if a.ndim == 2 else a[np.isfinite(a)]
    return np.sqrt(np.mean(a * a, axis=0)) if len(a) else np.full(a.shape[1:], np.nan)


def axis_usage(d):
    """Signed usage of Table II: position -1 at q_min, +1 at q_max; velocity v / v_max; u / u_max."""
    q_min, q_max = np.array(TABLE_II["q_min"]), np.array(TABLE_II["q_max"])
    pos = (2.0 * d["q"] - (q_max + q_min)) / (q_max - q_min)
    vel = d["v"] / np.array(TABLE_II["v_max"])
    acc = d["u"] / np.array(TABLE_II["u_max"])
    return pos, vel, acc


def same_reference(a, b, tolerance=1e-9):
    """True if a and b have the same reference values at their common sample times (within rounding)."""
    ta, tb = a["time"], b["time"]
    if abs(ta[0] - tb[0]) > 1e-6:
        return False
    # An offline solution of `cms_offline --end_hold=S` goes on S seconds past the recording's end.
    end_a = ta[-1] - float(a["attrs"].get("end_hold", 0.0))
    end_b = tb[-1] - float(b["attrs"].get("end_hold", 0.0))
    span = min(ta[-1], tb[-1])
    if abs(end_a - end_b) > max(sample_spacing(a), sample_spacing(b)) * (1 + 1e-9):
        return False
    common = tb[tb <= span + 1e-9]
    idx = np.searchsorted(ta, common - 1e-7)
    ok = (idx < len(ta))
    idx, common = idx[ok], common[ok]
    hit = np.abs(ta[idx] - common) < 1e-6
    if hit.sum() == 0:
        return False
    ya = a["y_reference"][idx[hit]]
    yb = b["y_reference"][np.searchsorted(tb, common[hit] - 1e-7)]
    scale = np.maximum(1.0, np.abs(ya))
    return bool(np.all(np.abs(ya - yb) <= tolerance * scale))


# ---------------------------------------------------------------------------------------------- drawing

def save(fig, out_dir, stem):
    png = os.path.join(out_dir, stem + ".png")
    svg = os.path.join(out_dir, stem + ".svg")
    fig.savefig(png, metadata={"Software": None})
    fig.savefig(svg, metadata={"Date": None, "Creator": None})
    plt.close(fig)
    return stem


def tracked_signal(d, shift_override):
    """What the comparison of paper Sec. VII uses: a run's measurement shifted back by the plant's delay
    (its time base kept), else the model output."""
    if d["kind"] == "run":
        shift, _ = measurement_shift(d, shift_override)
        return shifted(d["y_measured"], int(round(shift / sample_spacing(d))))
    return d["y_model"]


def detail_window(d, shift_override, width=DETAIL_WINDOW):
    """[begin, end] (time from the first row) of the `width` s where the tracking error, each channel
    normalised by its reference's spread, is largest (a 1 s moving average); None if the file is short."""
    t = d["time"] - d["time"][0]
    if t[-1] <= 1.5 * width or d["kind"] == "recording":
        return None
    ref = d["y_reference"]
    spread = np.maximum(np.std(ref, axis=0), np.array([0.05] * 3 + [0.005] * 3))
    err = np.nan_to_num((tracked_signal(d, shift_override) - ref) / spread)
    score = np.sum(err * err, axis=1)
    k = max(1, int(round(1.0 / sample_spacing(d))))
    smooth = np.convolve(score, np.ones(k) / k, mode="same")
    centre = float(t[int(np.argmax(smooth))])
    begin = min(max(0.0, centre - width / 2), t[-1] - width)
    return begin, begin + width


def channel_figure(d, out_dir, stem, shift_override, window=None):
    kind = d["kind"]
    t = d["time"] - d["time"][0]
    fig, axes = plt.subplots(3, 2, figsize=(11, 7.5), sharex=True)
    title = {"recording": "Reference recording", "offline": f"Offline solution ({d.get('model')})",
             "run": f"Closed-loop run ({d.get('model')} controller)",
             "live": f"Live log ({d.get('model')} controller)"}[kind]
    note = ""
    shift_samples = 0
    if kind == "run":
        shift, source = measurement_shift(d, shift_override)
        shift_samples = int(round(shift / sample_spacing(d)))
        note = f"\nmeasurement shifted back by the plant's delay, {1e3 * shift:.0f} ms ({source})"
    span = "" if window is None else f", detail {window[0]:.1f}-{window[1]:.1f} s (largest error)"
    fig.suptitle(f"{title}: {os.path.basename(d['path'])}{span}{note}")
    for c in range(6):
        ax = axes[c % 3, c // 3]
        s = CHANNEL_SCALE[c]
        ax.plot(t, s * d["y_reference"][:, c], color=COLORS["reference"], lw=1.4, label="reference")
        if kind == "run":
            if window is not None:
                ax.plot(t, s * d["y_measured"][:, c], color=COLORS["measured"], lw=0.8,
                        label="measured (IMU) at t")
            ax.plot(t, s * shifted(d["y_measured"], shift_samples)[:, c], color=COLORS["shifted"], lw=0.9,
                    label=f"measured at t + {1e3 * shift_samples * sample_spacing(d):.0f} ms")
        if kind != "recording":
            ax.plot(t, s * d["y_model"][:, c], color=COLORS["model"], lw=1.0, ls="--",
                    label=f"model output ({d['model']})")
        ax.set_ylabel(f"{CHANNEL_LABELS[c]} [{CHANNEL_UNITS[c]}]")
        if window is not None:
            ax.set_xlim(*window)
            inside = (t >= window[0]) & (t <= window[1])
            _fit_ylim(ax, [s * d["y_reference"][inside, c]] +
                      ([s * shifted(d["y_measured"], shift_samples)[inside, c]] if kind == "run" else []))
        if c % 3 == 2:
            ax.set_xlabel("time [s]")
    legend_below(fig, axes[0, 0])
    return save(fig, out_dir, stem)


def legend_below(fig, ax):
    """One legend for all panels, under them (it never hides a curve)."""
    handles, labels = ax.get_legend_handles_labels()
    rows = (len(handles) + 2) // 3
    fig.legend(handles, labels, loc="lower center", ncol=min(3, len(handles)), frameon=False)
    fig.tight_layout(rect=(0, 0.035 * rows + 0.01, 1, 1))


def _fit_ylim(ax, arrays):
    values = np.concatenate([a[np.isfinite(a)] for a in arrays])
    if len(values) == 0:
        return
    low, high = float(values.min()), float(values.max())
    pad = max(0.08 * (high - low), 1e-3)
    ax.set_ylim(low - pad, high + pad)


def axis_usage_figure(d, out_dir, stem):
    t = d["time"] - d["time"][0]
    usage = axis_usage(d)
    fig, axes = plt.subplots(3, 1, figsize=(11, 7.5), sharex=True)
    fig.suptitle(f"Axis usage of Table II's limits ({d['model']} {d['kind']}): {os.path.basename(d['path'])}\n"
                 "|value| / limit per axis; 1 (dark red) = at the limit")
    names = ["position (-1 at q_min, +1 at q_max)", "velocity v / v_max", "acceleration u / u_max"]
    dt = sample_spacing(d)
    image = None
    for k, ax in enumerate(axes):
        a = np.abs(usage[k]).T
        image = ax.imshow(a, aspect="auto", cmap="YlOrRd", vmin=0.0, vmax=1.0, interpolation="nearest",
                          extent=[t[0] - dt / 2, t[-1] + dt / 2, 7.5, -0.5])
        ax.set_yticks(range(8))
        ax.set_yticklabels([f"{AXIS_NAMES[i]}  max {np.max(a[i]):.2f}" for i in range(8)])
        ax.set_title(names[k], loc="left")
        ax.grid(False)
    axes[-1].set_xlabel("time [s]")
    fig.tight_layout(rect=(0, 0, 0.92, 1))
    cax = fig.add_axes([0.93, 0.1, 0.015, 0.75])
    cax.grid(False)
    fig.colorbar(image, cax=cax, label="|usage|")
    return save(fig, out_dir, stem)


def timing_stats(x):
    x = np.sort(x)
    n = len(x)
    p99 = x[min(n - 1, max(0, int(math.ceil(0.99 * n)) - 1))]
    return {"median": float(np.median(x)), "p99": float(p99), "max": float(x[-1]), "count": n}


def timing_figure(d, out_dir, stem):
    budget = float(d["attrs"].get("sample_time", DEFAULT_SAMPLE_TIME))
    series = [("preparation", d["preparation"]), ("feedback", d["feedback"]),
              ("preparation + feedback", d["preparation"] + d["feedback"])]
    if d.get("latency_answer") is not None:
        series.append(("answer latency (datagram in -> answer out)", d["latency_answer"]))
    fig, axes = plt.subplots(len(series), 1, figsize=(9, 2.3 * len(series) + 0.6), sharex=True)
    fig.suptitle(f"RTI timing per cycle ({d['model']}): {os.path.basename(d['path'])}; "
                 f"budget t_s = {1e3 * budget:g} ms")
    positive = np.concatenate([s[s > 0] for _, s in series])
    low = max(1e-7, positive.min() if len(positive) else 1e-6)
    high = max(1.5 * budget, positive.max() if len(positive) else budget)
    bins = np.logspace(math.log10(low) - 0.05, math.log10(high) + 0.05, 80) * 1e3
    stats = {}
    for ax, (name, s) in zip(axes, series):
        st = timing_stats(s)
        over = int(np.sum(s > budget))
        stats[name] = dict(st, over_budget=over)
        ax.hist(np.maximum(s, low) * 1e3, bins=bins, color="tab:blue")
        ax.axvline(1e3 * budget, color="tab:red", lw=1.5, label=f"budget {1e3 * budget:g} ms")
        ax.axvline(1e3 * st["p99"], color="tab:purple", lw=1, ls="--", label=f"p99 {1e3 * st['p99']:.3g} ms")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.xaxis.set_major_formatter(matplotlib.ticker.FuncFormatter(lambda v, _: f"{v:g}"))
        ax.set_ylabel("cycles")
        ax.set_title(f"{name}: median {1e3 * st['median']:.3g} ms, max {1e3 * st['max']:.3g} ms, "
                     f"{over} of {st['count']} over budget", loc="left")
        ax.legend(loc="upper right")
    axes[-1].set_xlabel("time per cycle [ms] (log scale)")
    fig.tight_layout()
    return save(fig, out_dir, stem), stats


def label_of(d):
    return f"{d['model']} {'online' if d['kind'] in ('run', 'live') else 'offline'}"


def overlay_figure(items, out_dir, stem, title, shift_override, window=None):
    """Reference plus, per file, its model output and, for runs, the measurement shifted back by the
    plant's delay."""
    fig, axes = plt.subplots(3, 2, figsize=(11, 7.5), sharex=True)
    span = "" if window is None else f"; detail {window[0]:.1f}-{window[1]:.1f} s"
    fig.suptitle(title + span)
    base = items[0]
    t0 = base["time"][0]
    palette = ["tab:blue", "tab:red", "tab:green", "tab:purple", "tab:orange", "tab:brown"]
    for c in range(6):
        ax = axes[c % 3, c // 3]
        s = CHANNEL_SCALE[c]
        t_ref = base["time"] - t0
        ax.plot(t_ref, s * base["y_reference"][:, c], color="black", lw=1.6, label="reference")
        shown = [(t_ref, s * base["y_reference"][:, c])]
        for k, d in enumerate(items):
            color = palette[k % len(palette)]
            t = d["time"] - t0
            ax.plot(t, s * d["y_model"][:, c], color=color, lw=1.1, ls="-" if d["kind"] == "offline" else "--",
                    label=f"{label_of(d)}: model output")
            shown.append((t, s * d["y_model"][:, c]))
            if d["kind"] == "run":
                shift, _ = measurement_shift(d, shift_override)
                n = int(round(shift / sample_spacing(d)))
                y = s * shifted(d["y_measured"], n)[:, c]
                ax.plot(t, y, color=color, lw=0.7, alpha=0.5,
                        label=f"{label_of(d)}: measured at t + {1e3 * n * sample_spacing(d):.0f} ms")
                shown.append((t, y))
        ax.set_ylabel(f"{CHANNEL_LABELS[c]} [{CHANNEL_UNITS[c]}]")
        if window is not None:
            ax.set_xlim(*window)
            _fit_ylim(ax, [y[(t >= window[0]) & (t <= window[1])] for t, y in shown])
        if c % 3 == 2:
            ax.set_xlabel("time [s]")
    legend_below(fig, axes[0, 0])
    return save(fig, out_dir, stem)


# ----------------------------------------------------------------------------------------------- battery

def read_battery(directory):
    runs = []
    for name in sorted(os.listdir(directory)):
        if name.endswith(".h5"):
            d = read_file(os.path.join(directory, name))
            if d["kind"] != "run" or "signal" not in d["attrs"]:
                raise InputFailure(f"{os.path.join(directory, name)}: not a battery run (a closed-loop run with a "
                                   "`signal` attribute, as cms_table5 --runs_dir writes)")
            runs.append(d)
    if not runs:
        raise InputFailure(f"{directory}: no .h5 runs in the directory")
    table = None
    json_path = os.path.join(directory, "table5.json")
    if os.path.isfile(json_path):
        try:
            with open(json_path, encoding="utf-8") as f:
                table = json.load(f)
        except (OSError, ValueError) as e:
            raise InputFailure(f"{json_path}: not readable JSON ({e})")
    return runs, table


def battery_grid_figure(runs, out_dir, stem, shift_override):
    signals = {}
    for d in runs:
        signals.setdefault(d["attrs"]["signal"], {})[d["model"]] = d
    order = sorted((s for s in signals if "signal_channel" in next(iter(signals[s].values()))["attrs"]),
                   key=lambda s: _battery_key(next(iter(signals[s].values()))["attrs"]))
    rows = [ch for ch in CHANNELS if any(next(iter(signals[s].values()))["attrs"]["signal_channel"] == ch
                                         for s in order)]
    per_row = {ch: [s for s in order if next(iter(signals[s].values()))["attrs"]["signal_channel"] == ch]
               for ch in rows}
    cols = max(len(v) for v in per_row.values())
    fig, axes = plt.subplots(len(rows), cols, figsize=(max(8.0, 2.1 * cols + 0.8), 1.9 * len(rows) + 1.4),
                             squeeze=False)
    fig.suptitle("Table V battery: the excited channel of every signal\n"
                 "measured signal shifted back by the plant's delay; time 0 at the onset")
    for r, ch in enumerate(rows):
        c_index = CHANNELS.index(ch)
        for k in range(cols):
            ax = axes[r, k]
            if k >= len(per_row[ch]):
                ax.axis("off")
                continue
            name = per_row[ch][k]
            first = next(iter(signals[name].values()))
            t = first["time"] - float(first["attrs"].get("onset_time", 0.0))
            s = CHANNEL_SCALE[c_index]
            ax.plot(t, s * first["y_reference"][:, c_index], color="black", lw=1.2)
            for model in ("SM", "AM"):
                if model in signals[name]:
                    d = signals[name][model]
                    shift, _ = measurement_shift(d, shift_override)
                    y = shifted(d["y_measured"], int(round(shift / sample_spacing(d))))
                    ax.plot(d["time"] - float(d["attrs"].get("onset_time", 0.0)), s * y[:, c_index],
                            color=COLORS[model], lw=0.8)
            a = first["attrs"]
            ax.set_title(f"{a.get('signal_shape', '')} A={a.get('amplitude', 0):g} D={a.get('duration', 0):g}",
                         fontsize=8)
            ax.tick_params(labelsize=7)
            ax.set_xlim(-1.0, float(a.get("duration", 3.0)) + 3.0)
            if k == 0:
                ax.set_ylabel(f"{CHANNEL_LABELS[c_index]} [{CHANNEL_UNITS[c_index]}]")
            if r == len(rows) - 1:
                ax.set_xlabel("time since onset [s]", fontsize=8)
    handles = [matplotlib.lines.Line2D([], [], color="black", lw=1.2, label="reference"),
               matplotlib.lines.Line2D([], [], color=COLORS["SM"], lw=1.0, label="SM controller, measured"),
               matplotlib.lines.Line2D([], [], color=COLORS["AM"], lw=1.0, label="AM controller, measured")]
    fig.legend(handles=handles, loc="lower center", ncol=3, frameon=False)
    fig.tight_layout(rect=(0, 0.035, 1, 1))
    return save(fig, out_dir, stem)


def _battery_key(attrs):
    return (CHANNELS.index(attrs["signal_channel"]), str(attrs.get("signal_shape", "")),
            -float(attrs.get("amplitude", 0.0)), float(attrs.get("duration", 0.0)))


def table5_figure(table, out_dir, stem):
    rows = table["signal_rows"]
    outputs = table["outputs"]
    cells = {(c["signal"], c["output"]): c for c in table["cells"]}
    fig, axes = plt.subplots(2, 3, figsize=(13, 7.5))
    fig.suptitle("Table V: RMS tracking error, measured signal shifted back by the plant's delay; "
                 "simulation (this repository) beside the paper's measurements on the CMS\n"
                 f"{table.get('command', '')}", fontsize=9)
    x = np.arange(len(rows))
    width = 0.2
    series = [("sm", "SM (simulation)", "tab:orange", None), ("am", "AM (simulation)", "tab:green", None),
              ("paper_sm", "SM (paper)", "tab:orange", "//"), ("paper_am", "AM (paper)", "tab:green", "//")]
    for o, output in enumerate(outputs):
        ax = axes[o // 3, o % 3]
        for k, (key, label, color, hatch) in enumerate(series):
            values = [cells[(r, output)][key] for r in rows]
            ax.bar(x + (k - 1.5) * width, values, width, label=label, color=color if hatch is None else "white",
                   edgecolor=color, hatch=hatch)
        floor = [cells[(r, output)].get("noise_floor", np.nan) for r in rows]
        ax.plot(x, floor, "k_", markersize=14, mew=2, label="IMU noise floor (simulation)")
        ax.set_xticks(x)
        ax.set_xticklabels([r.replace("omega_", "w_") for r in rows], fontsize=8)
        ax.set_title(f"output {output} [{table['units'][o]}]")
        ax.set_xlabel("signal (channel excited)")
        ax.set_ylabel(f"RMS error [{table['units'][o]}]")
    axes[0, 0].legend(loc="upper left", fontsize=7)
    fig.tight_layout(rect=(0, 0, 1, 0.93))
    return save(fig, out_dir, stem)


# ------------------------------------------------------------------------------------------------ index

class Index:
    def __init__(self, title):
        self.title = title
        self.sections = []  # (heading, [paragraph lines], [figure stems], [table rows])

    def add(self, heading, lines, figures, table=None):
        self.sections.append((heading, lines, figures, table or []))

    def write(self, out_dir):
        md = [f"# {self.title}", "", "Written by `/usr/bin/python3 scripts/cms_report.py` from the files named "
              "below; every number is computed from them.", ""]
        h = ["<!DOCTYPE html>", "<html><head><meta charset=\"utf-8\">", f"<title>{html.escape(self.title)}</title>",
             "<style>body{font-family:sans-serif;max-width:1200px;margin:auto}img{max-width:100%}"
             "table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}"
             "</style></head><body>", f"<h1>{html.escape(self.title)}</h1>",
             "<p>Written by <code>/usr/bin/python3 scripts/cms_report.py</code> from the files named below; "
             "every number is computed from them.</p>"]
        for heading, lines, figures, table in self.sections:
            md += [f"## {heading}", ""] + [f"- {line}" for line in lines] + [""]
            h.append(f"<h2>{html.escape(heading)}</h2><ul>")
            h += [f"<li>{html.escape(line)}</li>" for line in lines]
            h.append("</ul>")
            if table:
                md.append("| " + " | ".join(table[0]) + " |")
                md.append("|" + "---|" * len(table[0]))
                md += ["| " + " | ".join(row) + " |" for row in table[1:]]
                md.append("")
                h.append("<table><tr>" + "".join(f"<th>{html.escape(c)}</th>" for c in table[0]) + "</tr>")
                h += ["<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in row) + "</tr>" for row in table[1:]]
                h.append("</table>")
            for stem in figures:
                md += [f"![{stem}]({stem}.png) ([SVG]({stem}.svg))", ""]
                h.append(f"<p><a href=\"{stem}.svg\"><img src=\"{stem}.png\" alt=\"{stem}\"></a></p>")
        h.append("</body></html>")
        with open(os.path.join(out_dir, "index.md"), "w", encoding="utf-8") as f:
            f.write("\n".join(md) + "\n")
        path = os.path.join(out_dir, "index.html")
        with open(path, "w", encoding="utf-8") as f:
            f.write("\n".join(h) + "\n")
        return path


def fmt(v):
    return "n/a" if v is None or not np.isfinite(v) else f"{v:.3g}"


def file_section(d, out_dir, stem, shift_override, index):
    figures = [channel_figure(d, out_dir, stem + "_channels", shift_override)]
    window = detail_window(d, shift_override)
    if window is not None:
        figures.append(channel_figure(d, out_dir, stem + "_channels_detail", shift_override, window))
    lines = [f"file `{d['path']}`: {d['kind']}, {len(d['time'])} rows every {1e3 * sample_spacing(d):.4g} ms, "
             f"{d['time'][-1] - d['time'][0]:.4g} s"]
    table = None
    if d["kind"] != "recording":
        a = d["attrs"]
        lines.append("attributes: " + ", ".join(f"{k} = {a[k]:.6g}" if isinstance(a[k], float) else f"{k} = {a[k]}"
                                                for k in ("model", "status", "objective", "plant",
                                                                             "supervisor_state", "fallbacks",
                                                                             "max_limit_violation") if k in a))
        e_model = rms(d["y_model"] - d["y_reference"]) * CHANNEL_SCALE
        header = ["", *[f"{c} [{u}]" for c, u in zip(CHANNELS, CHANNEL_TEXT_UNITS)]]
        table = [header, ["RMS(y_model - y_reference)", *map(fmt, e_model)]]
        if d["kind"] == "run":
            shift, source = measurement_shift(d, shift_override)
            n = int(round(shift / sample_spacing(d)))
            e_meas = rms(d["y_measured"] - d["y_reference"]) * CHANNEL_SCALE
            e_shift = rms(shifted(d["y_measured"], n)[: len(d["time"]) - n] -
                          d["y_reference"][: len(d["time"]) - n]) * CHANNEL_SCALE
            table.append(["RMS(y_measured - y_reference)", *map(fmt, e_meas)])
            table.append([f"same, measured {1e3 * n * sample_spacing(d):.0f} ms later", *map(fmt, e_shift)])
            lines.append(f"measurement shift: {1e3 * shift:g} ms ({source})")
        figures.append(axis_usage_figure(d, out_dir, stem + "_axes"))
        pos, vel, acc = axis_usage(d)
        worst = [(np.max(np.abs(u)), AXIS_NAMES[int(np.argmax(np.max(np.abs(u), axis=0)))]) for u in (pos, vel, acc)]
        lines.append("largest |usage| of Table II: position {:.3f} (axis {}), velocity {:.3f} (axis {}), "
                     "acceleration {:.3f} (axis {})".format(worst[0][0], worst[0][1], worst[1][0], worst[1][1],
                                                            worst[2][0], worst[2][1]))
        if d["preparation"] is not None and d["feedback"] is not None:
            stem_t, stats = timing_figure(d, out_dir, stem + "_timing")
            figures.append(stem_t)
            for name, st in stats.items():
                lines.append(f"{name}: median {1e3 * st['median']:.3g} ms, p99 {1e3 * st['p99']:.3g} ms, max "
                             f"{1e3 * st['max']:.3g} ms, {st['over_budget']} of {st['count']} cycles over budget")
    index.add(f"{os.path.basename(d['path'])} ({d['kind']})", lines, figures, table)


def unique_stem(path, used):
    base = os.path.splitext(os.path.basename(path.rstrip("/")))[0] or "input"
    stem, k = base, 2
    while stem in used:
        stem, k = f"{base}_{k}", k + 1
    used.add(stem)
    return stem


def overlays(files, out_dir, shift_override, index):
    """Overlays of trajectories that share a reference: online against offline of the same model, and SM
    against AM of the same kind."""
    trajectories = [d for d in files if d["kind"] in ("offline", "run", "live")]
    groups = []
    for d in trajectories:
        for g in groups:
            if same_reference(g[0], d):
                g.append(d)
                break
        else:
            groups.append([d])
    for gi, g in enumerate(groups):
        plots = []
        for model in ("SM", "AM"):
            pair = [d for d in g if d["model"] == model]
            if any(d["kind"] == "offline" for d in pair) and any(d["kind"] != "offline" for d in pair):
                plots.append((f"Online against offline ({model})", f"group{gi + 1}_{model}_online_vs_offline",
                              f"Online against offline, both {model}", pair))
        for kind, word in (("offline", "offline"), ("run", "online")):
            both = [d for d in g if d["kind"] == kind]
            if {d["model"] for d in both} == {"SM", "AM"}:
                plots.append((f"SM against AM ({word})", f"group{gi + 1}_SM_vs_AM_{word}",
                              f"SM against AM, {word}", both))
        for heading, stem, title, items in plots:
            names = ", ".join(os.path.basename(d["path"]) for d in items)
            figures = [overlay_figure(items, out_dir, stem, f"{title}, same reference: {names}", shift_override)]
            window = detail_window(next((d for d in items if d["kind"] == "run"), items[0]), shift_override)
            if window is not None:
                figures.append(overlay_figure(items, out_dir, stem + "_detail", f"{title}: {names}",
                                              shift_override, window))
            index.add(heading, [f"files: {', '.join(d['path'] for d in items)}",
                                "their /y_reference agree at the common sample times"], figures)
    if len(groups) > 1:
        index.add("References", [f"{len(groups)} different references among the trajectories: a file is overlaid "
                                 "only with files of the same reference"], [])


def main(argv):
    parser = argparse.ArgumentParser(description="Figures and an index page for the project's HDF5 files.")
    parser.add_argument("inputs", nargs="*", help="HDF5 files (Recording or Trajectory) or battery directories")
    parser.add_argument("--out", default="report", help="output directory (created)")
    parser.add_argument("--title", default="cms_report", help="title of the index page")
    parser.add_argument("--measurement_shift", type=float, default=None,
                        help="shift of /y_measured back in time [s] (default: the file's measurement_shift "
                             "attribute, 0 for an ideal plant, else 0.072)")
    parser.add_argument("--print_limits", action="store_true", help="print the Table II limits as JSON and exit")
    args = parser.parse_args(argv)
    if args.print_limits:
        print(json.dumps(TABLE_II))
        return 0
    if not args.inputs:
        parser.error("no input files")
    plt.rcParams.update(RC)
    os.makedirs(args.out, exist_ok=True)
    index = Index(args.title)
    used = set()
    files = []
    try:
        for path in args.inputs:
            if os.path.isdir(path):
                runs, table = read_battery(path)
                stem = unique_stem(path, used)
                figures = [battery_grid_figure(runs, args.out, stem + "_battery_grid", args.measurement_shift)]
                lines = [f"directory `{path}`: {len(runs)} closed-loop runs"]
                if table is not None:
                    figures.append(table5_figure(table, args.out, stem + "_table5"))
                    lines.append(f"Table V from {os.path.join(path, 'table5.json')}: {table.get('command', '')}")
                index.add(f"Battery {path}", lines, figures)
            else:
                files.append((read_file(path), unique_stem(path, used)))
        for d, stem in files:
            file_section(d, args.out, stem, args.measurement_shift, index)
        overlays([d for d, _ in files], args.out, args.measurement_shift, index)
    except InputFailure as e:
        print(f"cms_report: error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    page = index.write(args.out)
    print(f"cms_report: wrote {page}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
