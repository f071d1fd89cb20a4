#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Plots of kf-gnss-ins's results: the track, the horizontal error, the outage end errors, the biases.

Reads the folder OUT that kf-gnss-ins wrote (summary.json, track_<filter>.csv and, where the
smoother ran, track_<filter>_smoothed.csv) and writes PNGs. Needs only python3 and Debian's
python3-matplotlib (Agg backend, no display; python3-numpy comes with it).

    plot.py OUT [--out DIR] [--dpi 100]

writes into DIR (default OUT/plots):
  map.png      east/north track: RTK fixes (grey, thick red inside the outages, numbered) and the
               causal track of every filter
  error.png    horizontal error against time (log), one panel per filter on a shared time axis:
               causal error with its 3σ horizontal bound 3·sqrt(σn²+σe²) (shaded), the smoothed
               error and 3σ (black) where track_<filter>_smoothed.csv exists, outages shaded
               (red), fixes rejected outside the outages marked ×
  outages.png  per outage and filter: the causal error at its end (solid) and the smoothed largest
               error during it (hatched), the causal 3σ at the end as a black tick, and the
               targets of the data set (drive: median 3 m, every outage 8 m; walk: 2.5 m), log y
  biases.png   accelerometer [mg] and gyro [°/h] bias estimates, x/y/z, one line style per filter
and prints a table per filter: median and max end error, RMS outside the outages (causal and
smoothed). A filter whose CSV is missing or unreadable is left out of the plots with a note on
stderr; without summary.json the filters come from track_*.csv and the outages from the CSV's
outage column (no outages.png, no table). A summary.json not written by kf-gnss-ins: exit 2.
"""

import argparse
import csv
import glob
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "common"))
from plot_style import finish, legend_right, plain_log_ticks  # noqa: E402

G = 9.80665  # m/s² per g
RADPS_TO_DEGPH = 180.0 / math.pi * 3600.0
TARGETS = {"drive": [(3.0, "median target 3 m"), (8.0, "every-outage target 8 m")],
           "walk": [(2.5, "target 2.5 m")]}
STYLES = ["-", "--", ":", "-."]
COLOURS = ["C0", "C1", "C2", "C4", "C5", "C6", "C8", "C9"]  # no red: red marks the outages
OUTAGE_COLOUR = "#f4b6b6"


def warn(msg):
    print("plot.py: " + msg, file=sys.stderr)


def read_track(path):
    """Columns of a track CSV as float arrays by header name; None if missing or unreadable."""
    if not os.path.exists(path):
        return None
    try:
        with open(path, newline="") as f:
            rows = [r for r in csv.reader(f) if r]
        if not rows:
            raise ValueError("empty file")
        header = [h.strip() for h in rows[0]]
        data = np.array([[float(v) for v in r] for r in rows[1:]], dtype=float)
        if data.ndim != 2 or data.shape[1] != len(header):
            raise ValueError("no data rows, or rows not matching the header")
    except (OSError, ValueError, IndexError) as e:
        warn("%s unreadable (%s): left out" % (path, e))
        return None
    return {name: data[:, i] for i, name in enumerate(header)}


def windows_from(track):
    """The (start, end) times of the runs of outage = 1 in a track."""
    t, flag = track["t_s"], (track["outage"] > 0.5).astype(int)
    d = np.diff(np.r_[0, flag, 0])
    return [(t[a], t[b - 1]) for a, b in zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1))]


def shade_outages(ax, windows):
    for k, (a, b) in enumerate(windows):
        ax.axvspan(a, b, color=OUTAGE_COLOUR, lw=0, zorder=0, label="GNSS outage" if k == 0 else None)


def fig_map(runs, windows, out, dpi):
    ref = runs[0]["causal"]
    e, n = ref["rtk_e_m"], ref["rtk_n_m"]
    fig, ax = plt.subplots(figsize=(8.5, 7))
    ax.plot(e, n, color="0.55", lw=0.8, label="RTK fixes")
    inside = ref["outage"] > 0.5
    ax.plot(np.where(inside, e, np.nan), np.where(inside, n, np.nan), color="r", lw=3.5,
            alpha=0.55, solid_capstyle="butt", label="RTK inside the outages")
    for run in runs:
        tr = run["causal"]
        ax.plot(tr["e_m"], tr["n_m"], color=run["colour"], ls=run["style"], lw=0.9,
                label=run["name"])
    ax.plot(e[0], n[0], "k^", ms=7, label="start")
    for k, (a, _) in enumerate(windows):
        i = int(np.argmin(np.abs(ref["t_s"] - a)))
        ax.annotate(str(k + 1), (e[i], n[i]), xytext=(5, 5), textcoords="offset points",
                    color="r", fontsize=9, weight="bold")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set(xlabel="east [m]", ylabel="north [m]",
           title="Track from the first fix (outages numbered as in outages.png)")
    ax.grid(alpha=0.3)
    legend_right(ax)
    finish(fig, os.path.join(out, "map.png"), dpi)


def fig_error(runs, windows, out, dpi):
    curves = []  # (run, kind, t, error, 3σ)
    for run in runs:
        for kind in ("causal", "smoothed"):
            tr = run[kind]
            if tr is not None:
                curves.append((run, kind, tr["t_s"], tr["err_h_m"],
                               3.0 * np.hypot(tr["sigma_n_m"], tr["sigma_e_m"])))
    values = np.concatenate([np.r_[c[3], c[4]] for c in curves])
    values = values[np.isfinite(values) & (values > 0)]
    lo = max(1e-3, 0.5 * values.min()) if values.size else 1e-3
    hi = 1.5 * values.max() if values.size else 1.0
    fig, axes = plt.subplots(len(runs), 1, figsize=(10, 0.8 + 2.6 * len(runs)), sharex=True,
                             squeeze=False)
    axes = axes[:, 0]
    for ax, run in zip(axes, runs):
        shade_outages(ax, windows)
        for r, kind, t, err, s3 in curves:
            if r is not run:
                continue
            if kind == "causal":
                ax.fill_between(t, lo, np.maximum(s3, lo), color=run["colour"], alpha=0.18, lw=0,
                                label="causal 3σ horizontal")
                ax.plot(t, np.maximum(err, lo), color=run["colour"], lw=1.0, label="causal error")
            else:
                ax.plot(t, np.maximum(s3, lo), color="k", lw=0.8, ls="--",
                        label="smoothed 3σ horizontal")
                ax.plot(t, np.maximum(err, lo), color="k", lw=0.9, label="smoothed error")
        tr = run["causal"]
        rej = (tr["used"] < 0.5) & (tr["outage"] < 0.5)
        if rej.any():
            ax.plot(tr["t_s"][rej], np.maximum(tr["err_h_m"][rej], lo), "x", color="m", ms=4,
                    label="fix rejected")
        ax.set_yscale("log")
        ax.set_ylim(lo, hi)
        plain_log_ticks(ax)
        ax.set(ylabel="horizontal error [m]", title=run["name"])
        ax.grid(alpha=0.3, which="both")
        legend_right(ax)
    axes[-1].set_xlabel("time from the first GNSS epoch [s]")
    finish(fig, os.path.join(out, "error.png"), dpi)


def fig_outages(runs, summary, out, dpi):
    """Per outage and filter: the causal error at the outage's end (solid; the number the data
    card scores) and the smoothed largest error during it (hatched: the smoothed end error is
    always tiny, since the next fix is used)."""
    bars = []  # (run, kind, values, causal 3σ at the end or None, median)
    for run in runs:
        res = run["result"]
        if res.get("outages"):
            bars.append((run, "causal end",
                         [o.get("end_horizontal_m", np.nan) for o in res["outages"]],
                         [o.get("sigma3_horizontal_end_m", np.nan) for o in res["outages"]],
                         res.get("median_end_horizontal_m")))
        sm = res.get("smoothed")
        if isinstance(sm, dict) and sm.get("outages"):
            bars.append((run, "smoothed max",
                         [o.get("max_horizontal_m", np.nan) for o in sm["outages"]], None,
                         sm.get("median_max_horizontal_m")))
    if not bars:
        raise ValueError("no per-outage results in summary.json")
    wins = summary.get("outages") or runs[0]["result"].get("outages") or []
    n = max([len(wins)] + [len(b[2]) for b in bars])
    x = np.arange(1, n + 1)
    width = 0.8 / len(bars)
    fig, ax = plt.subplots(figsize=(min(14.0, max(7.0, 1.2 + 1.1 * n)), 4.8))
    for k, (run, kind, values, s3, med) in enumerate(bars):
        pos = x[:len(values)] - 0.4 + width * (k + 0.5)
        label = "%s %s" % (run["name"], kind)
        if isinstance(med, (int, float)):
            label += " (median %.2f m)" % med
        if kind.startswith("causal"):
            ax.bar(pos, values, width, color=run["colour"], label=label)
        else:
            ax.bar(pos, values, width, facecolor="white", edgecolor=run["colour"],
                   hatch="///", lw=1.0, label=label)
        if s3 is not None:
            ax.scatter(pos, s3, marker="_", s=max(30.0, 600.0 * width), color="k", zorder=3,
                       label="causal 3σ at the outage end" if k == 0 else None)
    for (value, label), colour in zip(TARGETS.get(summary.get("data"), []), ("C2", "C3")):
        ax.axhline(value, color=colour, ls="--", lw=1.2, label=label)
    ticks = ["%d" % i for i in x]
    for i, w in enumerate(wins[:n]):
        if isinstance(w, dict) and "start_s" in w:
            ticks[i] += "\n%g s" % w["start_s"]
    ax.set_xticks(x)
    ax.set_xticklabels(ticks, fontsize=8)
    ax.set_yscale("log")  # the smoothed errors are an order of magnitude below the causal ones
    plain_log_ticks(ax)
    ax.set(xlabel="outage (and its start)", ylabel="horizontal error [m]",
           title="Outages of %s: causal error at the end, smoothed largest error"
           % summary.get("data", "?"))
    ax.grid(alpha=0.3, axis="y", which="both")
    legend_right(ax)
    finish(fig, os.path.join(out, "outages.png"), dpi)


def fig_biases(runs, windows, out, dpi):
    fig, axes = plt.subplots(3, 2, figsize=(12, 7), sharex=True)
    spec = (("ba_", 1000.0 / G, "acc", "mg"), ("bg_", RADPS_TO_DEGPH, "gyro", "°/h"))
    for row, axis in enumerate("xyz"):
        for col, (key, scale, what, unit) in enumerate(spec):
            ax = axes[row, col]
            shade_outages(ax, windows)
            for run in runs:
                tr = run["causal"]
                ax.plot(tr["t_s"], tr[key + axis] * scale, color=run["colour"], ls=run["style"],
                        lw=1.2, label=run["name"])
            ax.set_ylabel("%s %s bias [%s]" % (what, axis, unit))
            ax.grid(alpha=0.3)
    axes[0, 0].set_title("accelerometer bias estimates")
    axes[0, 1].set_title("gyro bias estimates")
    for ax in axes[-1]:
        ax.set_xlabel("time from the first GNSS epoch [s]")
    legend_right(axes[0, 1])
    finish(fig, os.path.join(out, "biases.png"), dpi)


def print_table(runs):
    keys = ("median_end_horizontal_m", "max_end_horizontal_m", "rms_horizontal_outside_m",
            "rms_vertical_outside_m")
    print("%-8s %-9s %14s %12s %14s %14s" % ("filter", "", "median end [m]", "max end [m]",
                                             "RMS h out [m]", "RMS v out [m]"))
    for run in runs:
        for kind, block in (("causal", run["result"]), ("smoothed", run["result"].get("smoothed"))):
            if isinstance(block, dict):
                vals = [block.get(k) for k in keys]
                cells = ["%.3f" % v if isinstance(v, (int, float)) else "-" for v in vals]
                print("%-8s %-9s %14s %12s %14s %14s" % ((run["name"], kind) + tuple(cells)))


def guarded(name, fn, *args):
    """Runs one figure; a missing column or key skips it with a note instead of a traceback."""
    try:
        fn(*args)
        return 1
    except (KeyError, ValueError, IndexError, TypeError, AttributeError) as e:
        plt.close("all")
        what = "missing column or key %s" % e if isinstance(e, KeyError) else "%s: %s" % (
            type(e).__name__, e)
        warn("%s skipped (%s)" % (name, what))
        return 0


def main(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("results", help="the folder kf-gnss-ins wrote (summary.json, track_*.csv)")
    p.add_argument("--out", help="where the PNGs go (default RESULTS/plots)")
    p.add_argument("--dpi", type=int, default=100)
    a = p.parse_args(argv)
    path = os.path.join(a.results, "summary.json")
    summary = None
    if os.path.exists(path):
        try:
            with open(path) as f:
                summary = json.load(f)
        except (OSError, ValueError) as e:
            warn("%s unreadable: %s" % (path, e))
            return 2
        if not isinstance(summary, dict) or summary.get("app") != "kf-gnss-ins":
            app = summary.get("app") if isinstance(summary, dict) else None
            warn("%s was not written by kf-gnss-ins (app: %r): refused" % (path, app))
            return 2
        results = [r for r in summary.get("results") or [] if isinstance(r, dict) and "filter" in r]
    else:
        warn("no %s: filters taken from track_*.csv, outages.png and the table skipped" % path)
        names = sorted(os.path.basename(f)[6:-4]
                       for f in glob.glob(os.path.join(a.results, "track_*.csv")))
        results = [{"filter": n} for n in names if not n.endswith("_smoothed")]
    runs = []
    for i, res in enumerate(results):
        name = str(res["filter"])
        base = os.path.join(a.results, "track_%s" % name)
        run = dict(name=name, result=res, colour=COLOURS[i % len(COLOURS)], style=STYLES[i % len(STYLES)],
                   causal=read_track(base + ".csv"), smoothed=read_track(base + "_smoothed.csv"))
        if run["causal"] is None:
            warn("no usable %s.csv: %s left out of map, error and biases" % (base, name))
        if res.get("smoothed") and run["smoothed"] is None:
            warn("no usable %s_smoothed.csv: smoothed error of %s not plotted" % (base, name))
        runs.append(run)
    out = a.out or os.path.join(a.results, "plots")
    os.makedirs(out, exist_ok=True)
    tracked = [r for r in runs if r["causal"] is not None]
    windows = []
    if summary and summary.get("outages"):
        windows = [(w["start_s"], w["end_s"]) for w in summary["outages"]
                   if isinstance(w, dict) and "start_s" in w and "end_s" in w]
    elif tracked and "outage" in tracked[0]["causal"]:
        windows = windows_from(tracked[0]["causal"])
    made = 0
    if tracked:
        made += guarded("map.png", fig_map, tracked, windows, out, a.dpi)
        made += guarded("error.png", fig_error, tracked, windows, out, a.dpi)
        made += guarded("biases.png", fig_biases, tracked, windows, out, a.dpi)
    else:
        warn("no usable track_<filter>.csv: map, error and biases skipped")
    if summary is not None and runs:
        made += guarded("outages.png", fig_outages, runs, summary, out, a.dpi)
        print_table(runs)
    if made == 0:
        warn("nothing plotted from %s" % a.results)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
