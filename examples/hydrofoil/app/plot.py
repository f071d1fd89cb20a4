#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Plots of kf-hydrofoil's results: the article's Figs. 4-9, the speed sweep and the literal-F case.

Reads the folders kf-hydrofoil wrote (summary.json, timeseries_<filter>.csv, sweep.json) and writes
PNGs. Needs only python3 and Debian's python3-matplotlib (Agg backend, no display).

    plot.py RESULTS [--out DIR] [--filter article] [--dpi 100]

RESULTS holds the folders of scripts/demo (each optional; a missing one skips its plots):
  fast/      FAST without the speed log (Figs. 4-9; the sigma of every filter found in it)
  fast-log/  FAST with the speed log (added to Figs. 7-9 when present)
  sweep/     --sweep (sweep.png)
  literal/   FAST with --F literal (literal_f.png, against fast/'s coupled run)
and those of the fault runs (examples/hydrofoil/README.md gives their commands):
  outage/    FAST with --gnss-outage (gnss_outage.png, against fast/'s fault-free run)
  jump/, jump-gate/  FAST with --gnss-jump, without and with --gate (gnss_jump.png)
"""

import argparse
import csv
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.ticker import FuncFormatter, MaxNLocator, NullLocator  # noqa: E402

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "common"))
from plot_style import (SpacedTicks, decade_multiples, finish, legend_right,  # noqa: E402
                        plain_log_ticks)

REQ = {"trim": 0.5, "height": 0.1, "aoa": 0.5}  # the article's requirements, 1 sigma at cruise
FILTERS = ["article", "ekf", "ukf", "sr-ekf", "sr-ukf"]
STATES = [
    ("dK", "heading"), ("dpsi", "trim"), ("dtheta", "roll"),
    ("dvN", "v_N"), ("dvh", "v_h"), ("dvE", "v_E"),
    ("dphi", "latitude"), ("dh", "height"), ("dlambda", "longitude"),
    ("bwz", "gyro bias"), ("bWx", "acc x bias"), ("bWy", "acc y bias"), ("bWz", "acc z bias"),
]
CRUISE = (120.0, 1080.0)
# One line style per filter, so that coinciding sigmas stay visible.
SIGMA_STYLE = [dict(lw=3.0, alpha=0.45), dict(lw=1.4, ls="--"), dict(lw=1.4, ls=":"),
               dict(lw=1.0, ls="-."), dict(lw=1.0, ls=(0, (1, 3)))]
# Windows the error panels of Figs. 7-9 draw the run in: 240, about 3 px each at the figure's width
# (5 samples of FAST's 1200 s at 1 Hz), see fig_output.
ENVELOPE_WINDOWS = 240


def read_csv(path):
    """Columns of a time-series CSV as lists of floats, by header name."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, data = rows[0], rows[1:]
    return {name: [float(r[i]) for r in data] for i, name in enumerate(header)}


def read_json(path):
    with open(path) as f:
        return json.load(f)


def shade_manoeuvres(ax, ts):
    """Grey bands where the heading turns, a tint where the speed changes (take-off, landing)."""
    t, rate = ts["t_s"], ts["heading_rate_true_degps"]
    speed = ts["speed_true_mps"]
    turning = [abs(r) > 0.05 for r in rate]
    accel = [i > 0 and abs(speed[i] - speed[i - 1]) > 1e-3 for i in range(len(speed))]
    for flags, colour, label in ((turning, "0.85", "turn"), (accel, "#fde6c8", "speed change")):
        start, first = None, True
        for i, on in enumerate(flags + [False]):
            if on and start is None:
                start = t[i]
            elif not on and start is not None:
                ax.axvspan(start, t[i - 1], color=colour, zorder=0, lw=0,
                           label=label if first else None)
                start, first = None, False


def timeseries(folder, filt):
    path = os.path.join(folder, "timeseries_%s.csv" % filt)
    return read_csv(path) if os.path.exists(path) else None


def band(ax, t, centre, sigma, colour):
    """centre ± sigma as a pale band."""
    ax.fill_between(t, [c - s for c, s in zip(centre, sigma)],
                    [c + s for c, s in zip(centre, sigma)], color=colour, alpha=0.2, lw=0,
                    label="estimate ±1σ")


def envelope(t, values, window):
    """Per run of `window` samples: its middle time, smallest and largest value."""
    mid, lo, hi = [], [], []
    for i in range(0, len(values), window):
        part = values[i:i + window]
        mid.append(0.5 * (t[i] + t[min(i + window, len(t)) - 1]))
        lo.append(min(part))
        hi.append(max(part))
    return mid, lo, hi


def symlog_error_axis(ax, linear, outer, mark):
    """A y axis linear within ±linear and logarithmic out to ±outer, the linear part about half of
    the height; labelled at 0, the linear part's steps, the powers of ten beyond, ±mark and 5 and
    2 times the powers of ten, in that order as long as their labels leave room."""
    decades = math.log10(outer / linear)
    ax.set_yscale("symlog", linthresh=linear, linscale=0.9 * max(decades, 0.5))
    steps = [v for v in MaxNLocator(nbins=4, steps=[1, 2, 2.5, 5, 10]).tick_values(0, linear)
             if 0 < v < 0.95 * linear]
    decade, more = ([v for v in decade_multiples(subs)(linear, outer) if v > linear]
                    for subs in ((1.0,), (5.0, 2.0)))
    wanted = [0.0] + [x for v in steps[::-1] + decade + [mark] + more for x in (v, -v)]
    ax.yaxis.set_major_locator(SpacedTicks(lambda vmin, vmax: wanted))
    ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: "%g" % v))
    ax.yaxis.set_minor_locator(NullLocator())


def fig_biases(ts, filt, out, dpi):
    """Figs. 4-5: bias estimates against the truth."""
    fig, ax = plt.subplots(figsize=(9, 3.6))
    shade_manoeuvres(ax, ts)
    ax.plot(ts["t_s"], ts["bias_true_gyro_degph"], "k--", lw=1.2, label="truth")
    band(ax, ts["t_s"], ts["bias_est_gyro_degph"], ts["sigma_bwz_degph"], "C0")
    ax.plot(ts["t_s"], ts["bias_est_gyro_degph"], "C0", lw=1.2, label="estimate (%s)" % filt)
    ax.set(xlabel="time [s]", ylabel="gyro z bias [°/h]",
           title="Fig. 4 — gyro bias: estimate against truth (FAST, one seed)")
    ax.grid(alpha=0.3)
    legend_right(ax)
    finish(fig, os.path.join(out, "fig4_gyro_bias.png"), dpi)

    fig, axes = plt.subplots(3, 1, figsize=(9, 6.4), sharex=True)
    for ax, axis in zip(axes, "xyz"):
        shade_manoeuvres(ax, ts)
        ax.plot(ts["t_s"], ts["bias_true_acc%s_mg" % axis], "k--", lw=1.2, label="truth")
        band(ax, ts["t_s"], ts["bias_est_acc%s_mg" % axis], ts["sigma_bW%s_mg" % axis], "C0")
        ax.plot(ts["t_s"], ts["bias_est_acc%s_mg" % axis], "C0", lw=1.2, label="estimate")
        ax.set_ylabel("acc %s bias [mg]" % axis)
        ax.grid(alpha=0.3)
    legend_right(axes[0])
    axes[0].set_title("Fig. 5 — accelerometer biases: estimate (%s) against truth (FAST)" % filt)
    axes[-1].set_xlabel("time [s]")
    finish(fig, os.path.join(out, "fig5_acc_bias.png"), dpi)


def fig_var_ratio(ts, filt, out, dpi):
    """Fig. 6: P_ii(t)/P_ii(0) for every state, log scale."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 5.2), sharey=True)
    groups = (STATES[:9], STATES[9:])
    titles = ("navigation states", "sensor biases")
    for ax, group, title in zip(axes, groups, titles):
        shade_manoeuvres(ax, ts)
        for i, (key, label) in enumerate(group):
            ax.semilogy(ts["t_s"], ts["var_ratio_" + key], color="C%d" % i, lw=1.1,
                        label="%s (%s)" % (label, key))
        ax.set(xlabel="time [s]", title=title)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=3)
    axes[0].set_ylabel("P_ii(t) / P_ii(0)")
    fig.suptitle("Fig. 6 — variance ratios, %s filter, FAST (grey: turns, tint: speed change)"
                 % filt, fontsize=11)
    finish(fig, os.path.join(out, "fig6_var_ratio.png"), dpi)


def fig_output(fast, fast_log, filt, key, out, dpi):
    """Figs. 7-9: sigma of every filter (top) and the actual error of one (bottom)."""
    spec = {
        "trim": ("trim", "deg", "°", "fig7_trim.png", "Fig. 7"),
        "height": ("height", "m", "m", "fig8_height.png", "Fig. 8"),
        "aoa": ("aoa", "deg", "°", "fig9_aoa.png", "Fig. 9"),
    }[key]
    col, unit, shown, name, label = spec
    ref = timeseries(fast, filt)
    t = ref["t_s"]
    err = [e - tr for e, tr in zip(ref["%s_est_%s" % (col, unit)], ref["%s_true_%s" % (col, unit)])]
    sig = ref["%s_sigma_%s" % (col, unit)]
    in_cruise = [abs(e) for e, tt in zip(err, t) if CRUISE[0] <= tt <= CRUISE[1]]
    lim = 1.3 * max(max(in_cruise), 3 * max(s for s, tt in zip(sig, t) if CRUISE[0] <= tt <= CRUISE[1]))
    # Does the error leave the cruise scale? The AoA's does at 0.5 m/s, by 10-100 times: its error
    # panel is then linear within the cruise scale and logarithmic beyond, and taller.
    wide = max(abs(e) for e in err) > lim
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(9.5, 7.6 if wide else 6.4), sharex=True,
                                      gridspec_kw=dict(height_ratios=(1, 1.5 if wide else 1)))
    # Per window of w samples (ENVELOPE_WINDOWS over the run, a few pixels each; see the error
    # panel below for why), σ is drawn as its largest value in the window: at 0.5 m/s the AoA's σ
    # swings by a factor of five between the 1 Hz fixes, and drawn sample by sample its five
    # curves were one band of ink. The reference filter's min-max band shows that swing; in
    # cruise, where σ changes slowly, the largest value per window is the curve itself.
    w = max(1, -(-len(t) // ENVELOPE_WINDOWS))
    seconds = w * (t[-1] - t[0]) / (len(t) - 1)
    shade_manoeuvres(top, ref)
    for i, f in enumerate(FILTERS):
        ts = timeseries(fast, f)
        if ts is not None:  # the five usually coincide: wide pale first, then thinner dashes
            tw, lo, hi = envelope(ts["t_s"], ts["%s_sigma_%s" % (col, unit)], w)
            if f == filt:
                top.fill_between(tw, lo, hi, color="C%d" % i, alpha=0.2, lw=0,
                                 label="σ %s, min-max per %g s" % (f, seconds))
            top.semilogy(tw, hi, color="C%d" % i, **SIGMA_STYLE[i], label="σ %s" % f)
    if fast_log:
        ts = timeseries(fast_log, filt)
        if ts is not None:
            top.semilogy(*envelope(ts["t_s"], ts["%s_sigma_%s" % (col, unit)], w)[0::2], color="k",
                         ls=":", lw=1.4, label="σ %s, with speed log" % filt)
    top.axhline(REQ[key], color="r", lw=1.5, label="requirement %g %s" % (REQ[key], shown))
    top.axvline(CRUISE[0], color="0.4", lw=0.8, ls="--")
    top.axvline(CRUISE[1], color="0.4", lw=0.8, ls="--")
    top.set(ylabel="1σ [%s] (log)" % shown,
            title="%s — %s: filter σ, largest per %g s (FAST; dashed: cruise window)" % (
                label, "angle of attack" if key == "aoa" else key, seconds))
    top.grid(alpha=0.3, which="both")
    # The height's σ spans less than a decade (0.05-0.18 m), where 1, 2, 5 times the powers of ten
    # left only 0.05 and 0.1 labelled: plain_log_ticks then labels 0.06, 0.07, … as well.
    plain_log_ticks(top)
    legend_right(top)

    shade_manoeuvres(bottom, ref)
    # At 0.5 m/s (before take-off, after landing) the hull-borne heave's vertical velocity (up to
    # 0.26 m/s, period 6 s) swings the AoA by ±25°, and its error (several degrees) and σ swing
    # with it within a few 1 Hz samples. Drawn as lines at the whole run's time scale (about two
    # samples a pixel) they filled their range with ink: a solid block, off the cruise scale too,
    # that hid σ and could not be read.
    # So per window of w samples (ENVELOPE_WINDOWS over the run, a few pixels each) the error's
    # min-max band is drawn (every extreme kept: no error magnitude is smoothed away, unlike a
    # running mean or RMS), and its line over it only in the windows it can be read in, those
    # whose samples span less than a quarter of the cruise scale (all of cruise); σ is drawn as
    # its largest value in the window, the outer edge its band had anyway.
    tw, err_lo, err_hi = envelope(t, err, w)
    sig_hi = envelope(t, sig, w)[2]
    line = [e if err_hi[i // w] - err_lo[i // w] < lim / 2 else float("nan")
            for i, e in enumerate(err)]
    bottom.fill_between(tw, [-s for s in sig_hi], sig_hi, color="C0", alpha=0.25, lw=0,
                        label="±1σ")
    bottom.plot(tw, [3 * s for s in sig_hi], color="C0", lw=0.6, ls="--", label="±3σ")
    bottom.plot(tw, [-3 * s for s in sig_hi], color="C0", lw=0.6, ls="--")
    bottom.fill_between(tw, err_lo, err_hi, color="k", alpha=0.3, lw=0,
                        label="error, min-max per %g s" % seconds)
    bottom.plot(t, line, color="k", lw=0.7, label="actual error (%s)" % filt)
    if wide:
        outer = 1.15 * max(max(abs(e) for e in err), 3 * max(sig))
        symlog_error_axis(bottom, lim, outer, REQ[key])
        lim = outer
    if REQ[key] < 1.2 * lim:
        lim = max(lim, 1.15 * REQ[key])
        bottom.axhline(REQ[key], color="r", lw=1.2, label="±requirement")
        bottom.axhline(-REQ[key], color="r", lw=1.2)
        note = ""
    else:
        note = " (requirement ±%g %s off scale)" % (REQ[key], shown)
    bottom.set_ylim(-lim, lim)
    bottom.set(xlabel="time [s]", ylabel="error [%s]%s" % (shown, " (symlog)" if wide else ""),
               title="estimate − truth, one seed%s" % note)
    bottom.grid(alpha=0.3)
    legend_right(bottom)
    finish(fig, os.path.join(out, name), dpi)


def fig_sweep(sweep, out, dpi):
    """sigma at cruise against the constant speed, without and with the log."""
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.9))
    spec = (("sigma_trim_deg_cruise", "trim", "°"), ("sigma_height_m_cruise", "height", "m"),
            ("sigma_aoa_deg_cruise", "aoa", "°"))
    filters = sorted({p.get("filter", "article") for p in sweep}, key=FILTERS.index)
    for ax, (col, key, shown) in zip(axes, spec):
        for fi, f in enumerate(filters):
            for log, style in ((False, "-o"), (True, "--s")):
                pts = sorted((p["speed_mps"], p[col]) for p in sweep
                             if p["speed_log"] == log and p.get("filter", "article") == f)
                if pts:
                    ax.plot([p[0] for p in pts], [p[1] for p in pts], style, ms=4,
                              color="C%d" % (fi * 2 + (1 if log else 0)),
                              label="%s%s" % (f, ", speed log" if log else ", no log"))
        ax.axhline(REQ[key], color="r", lw=1.5, label="requirement")
        ax.axvline(1.0, color="0.5", lw=0.8, ls=":")
        ax.set_xscale("log")
        ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: "%g" % v))
        if key == "aoa":
            ax.set_yscale("log")
            plain_log_ticks(ax)
        else:
            ax.set_ylim(0, 1.15 * REQ[key])
        ax.set(xlabel="constant speed U [m/s]", ylabel="1σ at cruise [%s]" % shown,
               title="angle of attack" if key == "aoa" else key)
        ax.grid(alpha=0.3, which="both")
    legend_right(axes[2])
    fig.suptitle("Speed sweep CONST(U): filter σ (mean over 120-1080 s) against speed", fontsize=11)
    finish(fig, os.path.join(out, "sweep.png"), dpi)


def fig_literal(coupled, literal, out, dpi):
    """The article-literal F against the coupled F in the 360° turn (800-980 s)."""
    fig, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for ax, ts, title in ((axes[0], coupled, "coupled F (baseline)"),
                          (axes[1], literal, "article-literal F")):
        sel = [i for i, t in enumerate(ts["t_s"]) if 700 <= t <= 1080]
        t = [ts["t_s"][i] for i in sel]
        err = [ts["trim_est_deg"][i] - ts["trim_true_deg"][i] for i in sel]
        sig = [ts["trim_sigma_deg"][i] for i in sel]
        ax.axvspan(800, 980, color="0.88", lw=0, label="360° turn")
        ax.fill_between(t, [-s for s in sig], sig, color="C0", alpha=0.3, lw=0, label="±1σ")
        ax.plot(t, [3 * s for s in sig], color="C0", lw=0.6, ls="--", label="±3σ")
        ax.plot(t, [-3 * s for s in sig], color="C0", lw=0.6, ls="--")
        ax.plot(t, err, "k", lw=0.8, label="trim error")
        ax.set(ylabel="trim error [°]", title=title)
        ax.grid(alpha=0.3)
        legend_right(ax)
    lim = max(abs(v) for ax in axes for v in ax.get_ylim())
    for ax in axes:
        ax.set_ylim(-lim, lim)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle("Trim error and σ in the 360° turn, FAST, one seed, article filter", fontsize=11)
    finish(fig, os.path.join(out, "literal_f.png"), dpi)


def fault_windows(folder, key):
    """The windows (start, end) of summary.json's options[key] (gnss_outages or gnss_jumps)."""
    path = os.path.join(folder, "summary.json")
    if not os.path.exists(path):
        return []
    return [(w["start_s"], w["start_s"] + w["duration_s"])
            for w in read_json(path)["options"].get(key, [])]


def fig_outage(reference, outage, windows, filt, out, dpi):
    """The sigmas while the filter coasts through GNSS outages, against the fault-free run."""
    spec = (("trim_sigma_deg", "trim σ [°]"), ("height_sigma_m", "height σ [m]"),
            ("sigma_dphi_m", "latitude σ [m]"), ("sigma_dvN_mps", "v_N σ [m/s]"))
    fig, axes = plt.subplots(len(spec), 1, figsize=(9, 8), sharex=True)
    for ax, (col, label) in zip(axes, spec):
        shade_manoeuvres(ax, reference)
        for k, (a, b) in enumerate(windows):
            ax.axvspan(a, b, color="#f4b6b6", lw=0, zorder=0,
                       label="GNSS outage" if k == 0 else None)
        ax.plot(reference["t_s"], reference[col], color="0.3", lw=1.0, ls="--",
                label="no outage")
        ax.plot(outage["t_s"], outage[col], color="C3", lw=1.2, label="with the outages")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    legend_right(axes[0])
    axes[0].set_title("GNSS outages: the %s filter coasts on the INS and recovers (FAST, one seed)"
                      % filt)
    axes[-1].set_xlabel("time [s]")
    finish(fig, os.path.join(out, "gnss_outage.png"), dpi)


def fig_jump(gated, free, windows, filt, out, dpi):
    """The latitude error through a jump of the position fixes, with and without the NIS gate."""
    fig, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for ax, ts, title in ((axes[0], free, "without the gate: the estimate follows the jump"),
                          (axes[1], gated, "with the NIS gate: the jumped fixes are rejected")):
        shade_manoeuvres(ax, ts)
        for k, (a, b) in enumerate(windows):
            ax.axvspan(a, b, color="#f4b6b6", lw=0, zorder=0,
                       label="position jump" if k == 0 else None)
        t, sig = ts["t_s"], ts["sigma_dphi_m"]
        ax.fill_between(t, [-3 * v for v in sig], [3 * v for v in sig], color="C0", alpha=0.25,
                        lw=0, label="±3σ")
        ax.plot(t, ts["err_dphi_m"], "k", lw=0.8, label="latitude error")
        ax.set(ylabel="latitude error [m]", title=title)
        ax.grid(alpha=0.3)
        legend_right(ax)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle("GNSS position jump, FAST, one seed, %s filter" % filt, fontsize=11)
    finish(fig, os.path.join(out, "gnss_jump.png"), dpi)


def main(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("results", help="folder holding fast/, fast-log/, sweep/, literal/, outage/, "
                   "jump/, jump-gate/")
    p.add_argument("--out", help="where the PNGs go (default RESULTS/plots)")
    p.add_argument("--filter", default="article", choices=FILTERS,
                   help="whose time series Figs. 4-9 show (default article)")
    p.add_argument("--dpi", type=int, default=100)
    a = p.parse_args(argv)
    out = a.out or os.path.join(a.results, "plots")
    os.makedirs(out, exist_ok=True)
    fast, fast_log = os.path.join(a.results, "fast"), os.path.join(a.results, "fast-log")
    made = 0
    ts = timeseries(fast, a.filter)
    if ts is not None:
        fig_biases(ts, a.filter, out, a.dpi)
        fig_var_ratio(ts, a.filter, out, a.dpi)
        for key in ("trim", "height", "aoa"):
            fig_output(fast, fast_log if os.path.isdir(fast_log) else None, a.filter, key, out,
                       a.dpi)
        made += 6
    else:
        print("no %s: Figs. 4-9 skipped" % os.path.join(fast, "timeseries_%s.csv" % a.filter))
    sweep = os.path.join(a.results, "sweep", "sweep.json")
    if os.path.exists(sweep):
        fig_sweep(read_json(sweep), out, a.dpi)
        made += 1
    literal = timeseries(os.path.join(a.results, "literal"), "article")
    coupled = timeseries(fast, "article")
    if literal is not None and coupled is not None:
        fig_literal(coupled, literal, out, a.dpi)
        made += 1
    outage_dir = os.path.join(a.results, "outage")
    outage = timeseries(outage_dir, a.filter)
    reference = timeseries(fast, a.filter)
    if outage is not None and reference is not None:
        fig_outage(reference, outage, fault_windows(outage_dir, "gnss_outages"), a.filter, out,
                   a.dpi)
        made += 1
    jump_dir = os.path.join(a.results, "jump-gate")
    gated = timeseries(jump_dir, a.filter)
    free = timeseries(os.path.join(a.results, "jump"), a.filter)
    if gated is not None and free is not None:
        fig_jump(gated, free, fault_windows(jump_dir, "gnss_jumps"), a.filter, out, a.dpi)
        made += 1
    if made == 0:
        print("plot.py: nothing to plot in %s" % a.results, file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
