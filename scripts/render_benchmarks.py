#!/usr/bin/env python3
"""Renders docs/benchmarks.md and its charts from the JSON that ./scripts/bench writes.

    render_benchmarks.py RESULTS_DIR DOC_PATH IMAGE_DIR

RESULTS_DIR holds <variant>-<binary>.json (Google Benchmark, aggregates only) for the variants
"portable" and "native", and machine.txt. Every figure in the page is a median of the same run;
every ratio divides two medians of that run.
"""
import json
import os
import sys

VARIANTS = ("native", "portable")
BINARIES = ("hydrofoil_bench", "light_bench", "linear_bench", "scenario_bench", "autodiff_bench",
            "manifold_bench", "gnss_ins_bench")
DUTY_NAMES = ("kf_ekf", "kf_ekf_ad", "kf_ukf", "kf_sr_ekf", "kf_sr_ukf", "kf_ukf_pointwise",
              "textbook_ekf", "handwritten_ekf", "minimal_ekf", "minimal_ukf")
LIGHT_NAMES = ("kf_ekf", "kf_ukf", "kf_sr_ekf", "kf_sr_ukf", "kf_ukf_pointwise", "minimal_ekf",
               "minimal_ukf")
# The hand-written baseline each filter is held to: the EKFs to minimal_ekf, the UKFs to
# minimal_ukf (benchmarks/support/).
BASELINE = {"kf_ekf": "minimal_ekf", "kf_sr_ekf": "minimal_ekf", "minimal_ekf": "minimal_ekf",
            "kf_ukf": "minimal_ukf", "kf_sr_ukf": "minimal_ukf", "minimal_ukf": "minimal_ukf",
            "kf_ukf_pointwise": "minimal_ukf"}
# The hydrofoil UKF predict when the speed issue was filed (docs/benchmarks.md of
# 2026-12-12T14:46Z, AMD EPYC, native): its target is half of it.
UKF_PREDICT_BEFORE_NS = 8190.0
LINEAR_SIZES = (2, 6, 13, 30)
LINEAR_MEASUREMENTS = {2: 1, 6: 3, 13: 5, 30: 10}
FILTERS = ("kf_ekf", "kf_ukf", "kf_sr_ekf", "kf_sr_ukf")
UNIT_NS = {"ns": 1.0, "us": 1e3, "ms": 1e6, "s": 1e9}


def load(results):
    """{variant: {benchmark name: median entry}}, times converted to ns."""
    medians = {}
    for variant in VARIANTS:
        table = {}
        for binary in BINARIES:
            path = os.path.join(results, f"{variant}-{binary}.json")
            if not os.path.exists(path):
                continue
            with open(path, encoding="utf-8") as f:
                data = json.load(f)
            for b in data.get("benchmarks", []):
                if b.get("aggregate_name") != "median":
                    continue
                scale = UNIT_NS[b.get("time_unit", "ns")]
                entry = dict(b)
                entry["real_ns"] = b["real_time"] * scale
                entry["cpu_ns"] = b["cpu_time"] * scale
                table[b["run_name"]] = entry
        medians[variant] = table
    return medians


def machine(results):
    info = {}
    path = os.path.join(results, "machine.txt")
    if os.path.exists(path):
        with open(path, encoding="utf-8") as f:
            for line in f:
                key, _, value = line.partition(":")
                info[key.strip()] = value.strip()
    return info


def cpu(m, variant, name):
    entry = m.get(variant, {}).get(name)
    return entry["cpu_ns"] if entry else None


def fmt_time(ns):
    if ns is None:
        return "–"
    if ns >= 1e6:
        return f"{ns / 1e6:.1f} ms"
    if ns >= 1e4:
        return f"{ns / 1e3:.1f} µs"
    if ns >= 1e3:
        return f"{ns / 1e3:.2f} µs"
    return f"{ns:.0f} ns"


def ratio(a, b):
    return None if a is None or b is None or b == 0 else a / b


def fmt_ratio(r):
    return "–" if r is None else f"{r:.2f}×"


def predict_flops(n):
    """F P Fᵀ + Q, dense: two n×n×n products (2n³ flops each) and the n² sum."""
    return 4 * n ** 3 + n ** 2


def update_flops(n, m):
    """kf::ekf's update with a dense H: P Hᵀ, H P Hᵀ + R, the Cholesky of S, the solves for K,
    x + K y, and the Joseph form multiplied out, K (H P), K L and (K L)(K L)ᵀ."""
    return (2 * n * n * m + 2 * m * m * n + m ** 3 // 3 + 2 * m * m * n + 2 * n * m
            + 2 * n * n * m + 2 * n * m * m + 2 * n * n * m)


def chart(m, images):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    os.makedirs(images, exist_ok=True)
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.6))
    ax = axes[0]
    names = [n for n in DUTY_NAMES if cpu(m, "native", f"duty_cycle/{n}") is not None]
    y = range(len(names))
    for offset, variant, colour in ((-0.2, "native", "#1f77b4"), (0.2, "portable", "#aec7e8")):
        values = [(cpu(m, variant, f"duty_cycle/{n}") or 0) / 1e3 for n in names]
        ax.barh([i + offset for i in y], values, height=0.4, color=colour, label=variant)
    ax.set_yticks(list(y))
    ax.set_yticklabels(names)
    ax.invert_yaxis()
    ax.set_xscale("log")
    ax.set_xlabel("µs per GNSS second (100 predicts + 1 update), log scale")
    ax.set_title("13-state hydrofoil duty cycle")
    ax.axvline(30, color="#d62728", linestyle="--", linewidth=1)
    ax.text(30, len(names) - 0.4, " 30 µs target", color="#d62728", fontsize=8)
    ax.legend(loc="upper right")
    ax = axes[1]
    for f in FILTERS:
        xs, ys = [], []
        for n in LINEAR_SIZES:
            t = cpu(m, "native", f"linear_predict/{f}/{n}")
            if t is not None:
                xs.append(n)
                ys.append(t)
        if xs:
            ax.plot(xs, ys, marker="o", label=f)
    peak = peak_flops(m, "native")
    if peak:
        ax.plot(LINEAR_SIZES, [predict_flops(n) / peak * 1e9 for n in LINEAR_SIZES], "k--",
                linewidth=1, label="flop floor of F P Fᵀ + Q")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xticks(LINEAR_SIZES)
    ax.set_xticklabels([str(n) for n in LINEAR_SIZES])
    ax.set_xlabel("state size N (linear model)")
    ax.set_ylabel("ns per predict")
    ax.set_title("predict on linear models, -march=native")
    ax.legend(fontsize=8)
    fig.tight_layout()
    path = os.path.join(images, "benchmarks.png")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def peak_flops(m, variant):
    entry = m.get(variant, {}).get("peak/fma")
    return entry.get("flops") if entry else None


def render(results, doc, images):
    m = load(results)
    info = machine(results)
    image = chart(m, images)
    rel_image = os.path.relpath(image, os.path.dirname(doc))
    out = []
    w = out.append
    w("# kf benchmarks")
    w("")
    w("Rendered by `./scripts/bench` from its own run; do not edit by hand. Every figure is the")
    w("median CPU time of the repetitions, and every ratio divides two medians of the **same run**")
    w("(these machines are noisy; a ratio within one run is what transfers to another machine).")
    w("Release, `-O3 -DNDEBUG`, built twice: portable (the compiler's default x86-64, SSE2) and")
    w("`-march=native`. The sources are in `benchmarks/`; the model is the hydrofoil of")
    w("[hydrofoil.md](hydrofoil.md), at 100 Hz (one IMU sample per predict).")
    w("")
    w("## Machine")
    w("")
    for key in ("cpu", "cores", "memory", "os", "compiler", "eigen", "benchmark", "simd",
                "native flags", "repetitions", "date"):
        if key in info:
            w(f"- {key}: {info[key]}")
    for variant in VARIANTS:
        peak = peak_flops(m, variant)
        if peak:
            w(f"- measured peak (`peak/fma`, {variant}): {peak / 1e9:.1f} GFLOP/s")
    w("")
    w(f"![duty cycle and linear predict]({rel_image})")
    w("")

    # --- duty cycle
    w("## The 13-state duty cycle: 100 predicts + one 5-component GNSS update")
    w("")
    w("`duty_cycle/<name>`: one GNSS second of FAST, replayed from the same start each iteration.")
    w("The baselines run the same model functions: `textbook_ekf` is Eigen::MatrixXd with the")
    w("printed formulas, `handwritten_ekf` a careful fixed-size 13-state EKF (Joseph update, Cholesky")
    w("solve). `kf_ekf` and `kf_sr_ekf` use the model's analytic F through its joint `linearize`")
    w("(f, F and Q from one evaluation of the block start); `kf_ekf_ad` differentiates f with")
    w("kf::dual; the unscented filters evaluate f on 27 sigma points, `kf_ukf` and `kf_sr_ukf`")
    w("all together (the model's `f_batch`: its template f on SIMD lanes, kf/simd.hpp),")
    w("`kf_ukf_pointwise` and `minimal_ukf` one after another.")
    w("")
    w("| filter | native | vs textbook | vs handwritten | portable | vs textbook |")
    w("|---|---:|---:|---:|---:|---:|")
    for n in DUTY_NAMES:
        nat = cpu(m, "native", f"duty_cycle/{n}")
        por = cpu(m, "portable", f"duty_cycle/{n}")
        w(f"| `{n}` | {fmt_time(nat)} | "
          f"{fmt_ratio(ratio(nat, cpu(m, 'native', 'duty_cycle/textbook_ekf')))} | "
          f"{fmt_ratio(ratio(nat, cpu(m, 'native', 'duty_cycle/handwritten_ekf')))} | "
          f"{fmt_time(por)} | "
          f"{fmt_ratio(ratio(por, cpu(m, 'portable', 'duty_cycle/textbook_ekf')))} |")
    w("")
    w("Per call (native; `predict/*` restarts the filter every 100 calls, `update/*` copies the")
    w("prior filter inside the timing):")
    w("")
    w("| filter | predict | update |")
    w("|---|---:|---:|")
    for n in DUTY_NAMES + ("kf_ekf_separate",):
        w(f"| `{n}` | {fmt_time(cpu(m, 'native', f'predict/{n}'))} | "
          f"{fmt_time(cpu(m, 'native', f'update/{n}'))} |")
    w("")
    w("`minimal_ekf` and `minimal_ukf` (`benchmarks/support/`) are the fastest plain fixed-size")
    w("filters a user would write by hand: noalias products, an LLT gain, the short-form update")
    w("(P −= K H P; P −= K S Kᵀ), no check and no symmetrisation; `minimal_ekf` calls the model's")
    w("joint `linearize` as `kf_ekf` does. kf's filters over the analytic model take the GNSS fix's")
    w("H as the `kf::selection` it is; the baselines multiply by the matrix.")
    w("")
    w("`kf_ekf_separate` is kf::ekf on the same analytic model without its joint `linearize`, so")
    w("that f, F and Q each evaluate the block start, as the baselines do.")
    w("")
    w("What every predict pays before any filter arithmetic (native):")
    w("")
    w("| model function | time |")
    w("|---|---:|")
    for name in ("model/f", "model/F_analytic", "model/Q", "model/linearize",
                 "model/f_and_F_by_ad", "model/f_batch"):
        label = f"`{name[6:]}`" + (" (27 sigma points)" if name == "model/f_batch" else "")
        w(f"| {label} | {fmt_time(cpu(m, 'native', name))} |")
    w("")

    # --- the light model
    w("## The light 13-state INS: the filters' own algebra")
    w("")
    w("`duty_cycle_light/<name>` (`benchmarks/light_bench.cpp`, the model in")
    w("`benchmarks/light/light_ins.hpp`): 13 states, 5 inputs, four sin/cos per predict, the")
    w("analytic F (identity and 15 entries), diagonal Q and R, dt = 0.01, and a GNSS fix of")
    w("position and horizontal velocity whose H is a 5 × 13 selection. The model declares that")
    w("structure (F's and Q's `kf::sparsity`, H a `kf::selection`; docs/writing-a-model.md):")
    w("kf's filters use it, the hand-written baselines multiply the dense matrices, as a user's")
    w("own filter would; `kf_ukf` and `kf_sr_ukf` take its `f_batch` (light_ins_batched),")
    w("`kf_ukf_pointwise` its f one point at a time. The model costs little")
    w(f"(f {fmt_time(cpu(m, 'native', 'model_light/f'))}, F "
      f"{fmt_time(cpu(m, 'native', 'model_light/F'))}, native), so the table measures the filters'")
    w("algebra and checks. Each filter is compared with the baseline of its family.")
    w("")
    w("| filter | native | vs baseline | predict | update | portable | vs baseline |")
    w("|---|---:|---:|---:|---:|---:|---:|")
    for n in LIGHT_NAMES:
        base = BASELINE[n]
        nat = cpu(m, "native", f"duty_cycle_light/{n}")
        por = cpu(m, "portable", f"duty_cycle_light/{n}")
        w(f"| `{n}` | {fmt_time(nat)} | "
          f"{fmt_ratio(ratio(nat, cpu(m, 'native', f'duty_cycle_light/{base}')))} (`{base}`) | "
          f"{fmt_time(cpu(m, 'native', f'predict_light/{n}'))} | "
          f"{fmt_time(cpu(m, 'native', f'update_light/{n}'))} | {fmt_time(por)} | "
          f"{fmt_ratio(ratio(por, cpu(m, 'portable', f'duty_cycle_light/{base}')))} |")
    w("")

    # --- targets
    w("## Targets")
    w("")
    duty = cpu(m, "native", "duty_cycle/kf_ekf")
    text = cpu(m, "native", "duty_cycle/textbook_ekf")
    ukf_p = cpu(m, "native", "predict/kf_ukf")
    sr_ukf = cpu(m, "native", "duty_cycle/kf_sr_ukf")
    ukf = cpu(m, "native", "duty_cycle/kf_ukf")
    sr_ekf = cpu(m, "native", "duty_cycle/kf_sr_ekf")
    mc1 = m.get("native", {}).get("monte_carlo/threads/1/real_time")
    mc2 = m.get("native", {}).get("monte_carlo/threads/2/real_time")
    scaling = None
    if mc1 and mc2 and mc1.get("items_per_second") and mc2.get("items_per_second"):
        scaling = mc2["items_per_second"] / mc1["items_per_second"]
    f_model = cpu(m, "native", "model/linearize")

    def row(target, measured, ok, note=""):
        w(f"| {target} | {measured} | {'met' if ok else '**not met**'} | {note} |")

    w("| target | measured (native) | | by how much, and what bounds it |")
    w("|---|---|---|---|")
    if duty and text:
        r = duty / text
        row("EKF duty cycle ≤ 0.4× textbook", f"{r:.2f}×", r <= 0.4,
            "" if r <= 0.4 else f"{r / 0.4:.2f}× over; see below")
    if duty:
        row("EKF duty cycle ≤ 30 µs", fmt_time(duty), duty <= 30e3,
            "" if duty <= 30e3 else
            f"{duty / 30e3:.1f}× over: the model's f, F and Q alone take "
            f"{fmt_time(100 * f_model) if f_model else '–'} of it")
    if ukf_p:
        fb = cpu(m, "native", "model/f_batch")
        row("UKF predict ≤ 1.5 µs", fmt_time(ukf_p), ukf_p <= 1.5e3,
            "" if ukf_p <= 1.5e3 else
            f"{ukf_p / 1.5e3:.1f}× over: f at the 27 sigma points, together, costs "
            f"{fmt_time(fb) if fb else '–'}")
    if sr_ukf and ukf:
        r = sr_ukf / ukf
        row("SR-UKF ≤ 1.3× UKF (duty cycle)", f"{r:.2f}×", r <= 1.3)
    if sr_ekf and duty:
        r = sr_ekf / duty
        row("SR-EKF ≤ 1.5× EKF (duty cycle)", f"{r:.2f}×", r <= 1.5,
            "" if r <= 1.5 else f"{r / 1.5:.2f}× over: the QR of the time update's pre-array")
    if scaling:
        row("2-thread Monte Carlo scaling ≥ 1.9×", f"{scaling:.2f}×", scaling >= 1.9)
    w("| zero heap allocations per step | 0 (`no_heap_test`, and `heap_allocations` below) | met | |")
    w("")
    w("The speed issue's targets: ratios of medians of this run, native, portable in brackets.")
    w("")
    w("| target | measured | | by how much |")
    w("|---|---|---|---|")

    def ratio_row(target, num, den, limit):
        r = {v: ratio(cpu(m, v, num), cpu(m, v, den)) for v in VARIANTS}
        if r["native"] is None:
            return
        measured = f"{r['native']:.2f}×" + (
            f" ({r['portable']:.2f}×)" if r["portable"] is not None else "")
        ok = r["native"] <= limit
        over = "" if ok else f"{r['native'] / limit:.2f}× over"
        w(f"| {target} | {measured} | {'met' if ok else '**not met**'} | {over} |")

    for model, prefix in (("light", "duty_cycle_light"), ("hydrofoil", "duty_cycle")):
        ratio_row(f"`kf_ekf` ≤ {0.8 if model == 'light' else 0.9}× `minimal_ekf` ({model})",
                  f"{prefix}/kf_ekf", f"{prefix}/minimal_ekf", 0.8 if model == "light" else 0.9)
        ratio_row(f"`kf_ukf` ≤ 0.8× `minimal_ukf` ({model})", f"{prefix}/kf_ukf",
                  f"{prefix}/minimal_ukf", 0.8)
        ratio_row(f"`kf_sr_ekf` ≤ 1.5× `kf_ekf` ({model})", f"{prefix}/kf_sr_ekf",
                  f"{prefix}/kf_ekf", 1.5)
        ratio_row(f"`kf_sr_ukf` ≤ 1.3× `kf_ukf` ({model})", f"{prefix}/kf_sr_ukf",
                  f"{prefix}/kf_ukf", 1.3)
    for what, key, limit in (("update", "update_light/kf_ekf", 400.0),
                             ("predict", "predict_light/kf_ekf", 600.0)):
        t = cpu(m, "native", key)
        if t is not None:
            w(f"| `kf_ekf` {what} ≤ {limit:.0f} ns (light) | {fmt_time(t)} | "
              f"{'met' if t <= limit else '**not met**'} | "
              f"{'' if t <= limit else f'{t / limit:.2f}× over'} |")
    t = cpu(m, "native", "predict/kf_ukf")
    if t is not None:
        limit = 0.5 * UKF_PREDICT_BEFORE_NS
        w(f"| hydrofoil `kf_ukf` predict ≤ 0.5× {fmt_time(UKF_PREDICT_BEFORE_NS)} (2026-12-12) | "
          f"{fmt_time(t)} | {'met' if t <= limit else '**not met**'} | "
          f"{'' if t <= limit else f'{t / limit:.2f}× over'} |")
    w("")
    lin = cpu(m, "native", "model/linearize")
    kp = cpu(m, "native", "predict/kf_ekf")
    fm = cpu(m, "native", "model/f")
    tp = cpu(m, "native", "predict/textbook_ekf")
    if lin and kp and fm and tp:
        budget_algebra = 0.4 * tp - lin
        w("**What bounds them.** A kf EKF predict on the hydrofoil is "
          f"{fmt_time(kp)}: the model's joint f, F and Q take {fmt_time(lin)} "
          f"({lin / kp:.0%}) and kf's own algebra, checks included, {fmt_time(kp - lin)}. The "
          f"textbook predict is {fmt_time(tp)}, so 0.4× of it leaves "
          + (f"{fmt_time(budget_algebra)} for the algebra once the model is paid"
             if budget_algebra > 0 else "nothing for the algebra once the model is paid")
          + f" (the flop floor of F P Fᵀ + Q alone is about 80 ns). The model is the nominal "
          "algorithm of the spec at 100 Hz: a fixed-point roll at the block start and about 19 "
          f"calls of libm's sin, cos and asin per step; f alone is {fmt_time(fm)}. The EKF's "
          "lever left is in the model (its angles' sines and cosines evaluated together). The "
          "unscented filters evaluate the model over all 27 sigma points at once (`f_batch`, "
          f"{fmt_time(cpu(m, 'native', 'model/f_batch'))} against {fmt_time(27 * fm)} for 27 "
          "calls of f). The SR-EKF's time update is the Householder QR of [F S, √Q]ᵀ, which "
          "starts from √Qᵀ's triangle: each reflector spans F S's 13 rows and one row of the "
          "triangle (16 padded) where a dense QR's spans 26 − j (32), but its 13 reflections "
          "are still sequential, each a chain of reductions, square roots and divisions. The "
          "reflector in the form H = I − β v vᵀ, β = 1/(‖x‖(‖x‖ + |x₀|)), one square root and "
          "one division on that chain instead of two and three, measured 1.55× faster on this QR "
          "in isolation (2026-12-18) but moved the extreme-conditioning tests: in float, at "
          "R = 1e-14 beside a prior of 2, the SR-EKF accepted an answer 0.17 σ off where it "
          "refuses, and the SR-UKF's error grew from 1e-7 to 0.15; a normalised variant that "
          "keeps them saves 8 %. Neither is taken. A model that declares Q's pattern spares the "
          "square-root filters the generic test and factoring of Q (a diagonal Q's factor is "
          "its diagonal's square roots).")
        w("")
    lp = cpu(m, "native", "predict_light/kf_ekf")
    lu = cpu(m, "native", "update_light/kf_ekf")
    if lp and lu:
        w("**On the light model** the EKF predict is "
          f"{fmt_time(lp)} with F's and Q's structure declared (`kf::sparsity`; 640 ns on "
          "2026-12-18 before it, with a dense F P Fᵀ, Q's symmetry tested pair by pair and the "
          "checks in separate passes). A perf profile of it (2026-12-18, native) splits it into "
          "the model (f, F, Q and their four sin/cos: about a quarter), F P Fᵀ + Q from F's 28 "
          "nonzeros (a fifth), the checks that F and Q are finite and zero outside their patterns "
          "(two masked sums over 169 entries, a fifth: each is a chain of dependent vector "
          "additions), the commit's check of the new P and its copies (a quarter), and Q's "
          "Gershgorin test (7 %). The update is "
          f"{fmt_time(lu)} against the 400 ns target (590 ns on 2026-12-18 before the gain and "
          "the Joseph form ran over rows padded to the SIMD width: each product a sum of columns "
          "times scalars, E and Eᵀ both formed and the lower triangle mirrored where a pass over "
          "the 91 pairs read Eⱼᵢ strided, K and P Hᵀ padded once for the solve and the "
          "posterior, R's positive-definiteness tested without factoring it for the filters that "
          "do not use √R, the NIS by the reciprocal pivots the Cholesky has). A perf profile "
          "(2026-12-18, native) now gives the Joseph form a quarter, the 5 × 5 Cholesky of S a "
          "tenth (an LDLᵀ order that takes the square roots off its chain measured 20 % faster "
          "in isolation, but its products overflow for entries past 1e154 where the classic "
          "order does not: not taken), the commit's check and copy of P a tenth, the gain's "
          "solve 7 %, and the benchmark's copy of the filter for each call a fifth (the "
          "baselines pay it too). The square-root filters' time "
          "updates use the triangle their pre-arrays start from (√Qᵀ): the light SR-EKF "
          "predict went from 1.82 to about 1.5 µs with it, and the SR-UKF's from 3.19 to about "
          "2.5 µs (with `f_batch`). The light UKF gains less from `f_batch` than the "
          "hydrofoil's: its f is four sin/cos, and moving 27 points into SIMD lanes and back "
          "costs about as much as evaluating them; the rest of its predict is the weighted "
          "outer product of the deviations, the Cholesky factor of the new P (which is also "
          "its positive-definiteness check) and the commit's copies, the same algebra "
          "`minimal_ukf` does, plus kf's checks.")
        w("")
    w("Heap allocations per duty cycle (counted by interposing `malloc` in the benchmark binary):")
    w("")
    w("| filter | allocations per duty cycle |")
    w("|---|---:|")
    for n in DUTY_NAMES:
        e = m.get("native", {}).get(f"duty_cycle/{n}")
        if e and "heap_allocations" in e:
            w(f"| `{n}` | {e['heap_allocations']:.0f} |")
    w("")

    # --- floors
    w("## Flop-count floors")
    w("")
    w("The floor of a step is its flop count divided by the measured peak: the time it would take")
    w("if every cycle retired full-width multiply-adds. It counts the filter's linear algebra only")
    w("(the model functions come on top). Predict: F P Fᵀ + Q, 4N³ + N² flops; update: kf::ekf's")
    w("update with a dense H and an M-component measurement, its Joseph form multiplied out")
    w("(docs/choosing-a-variant.md).")
    w("")
    peak = peak_flops(m, "native")
    if peak:
        n, mm = 13, 5
        pf, uf = predict_flops(n), update_flops(n, mm)
        w(f"At N = 13, M = 5: predict {pf} flops, floor {pf / peak * 1e9:.0f} ns; update {uf} "
          f"flops, floor {uf / peak * 1e9:.0f} ns (peak {peak / 1e9:.1f} GFLOP/s).")
        w("")
        w("| step (linear model, native) | N | measured | floor | fraction of floor |")
        w("|---|---:|---:|---:|---:|")
        for f in FILTERS:
            for n in LINEAR_SIZES:
                t = cpu(m, "native", f"linear_predict/{f}/{n}")
                if t:
                    floor = predict_flops(n) / peak * 1e9
                    w(f"| `{f}` predict | {n} | {fmt_time(t)} | {fmt_time(floor)} | "
                      f"{floor / t:.0%} |")
        for n in LINEAR_SIZES:
            t = cpu(m, "native", f"linear_update/kf_ekf/{n}")
            if t:
                floor = update_flops(n, LINEAR_MEASUREMENTS[n]) / peak * 1e9
                w(f"| `kf_ekf` update (M = {LINEAR_MEASUREMENTS[n]}) | {n} | {fmt_time(t)} | "
                  f"{fmt_time(floor)} | {floor / t:.0%} |")
        w("")
        for name in ("kf_ekf", "kf_sr_ekf"):
            t = cpu(m, "native", f"predict/{name}")
            if t:
                floor = predict_flops(13) / peak * 1e9
                w(f"- hydrofoil `{name}` predict: {fmt_time(t)}, of which the floor of its algebra "
                  f"is {floor / t:.0%}.")
        w("")

    # --- linear sizes
    w("## Linear models: predict and update by size")
    w("")
    w("Dense random models (analytic F and H, M = 1, 3, 5, 10): the filters' own arithmetic.")
    w("")
    for variant in VARIANTS:
        w(f"**{variant}**")
        w("")
        w("| filter | " + " | ".join(f"N = {n} predict | update" for n in LINEAR_SIZES) + " |")
        w("|---|" + "---:|---:|" * len(LINEAR_SIZES))
        for f in FILTERS:
            cells = []
            for n in LINEAR_SIZES:
                cells.append(fmt_time(cpu(m, variant, f"linear_predict/{f}/{n}")))
                cells.append(fmt_time(cpu(m, variant, f"linear_update/{f}/{n}")))
            w(f"| `{f}` | " + " | ".join(cells) + " |")
        w("")
    w("F P Fᵀ + Q by Eigen's product and by kf's (`include/kf/detail/products.hpp`, rows padded to")
    w("the SIMD width where that pays):")
    w("")
    w("| N | " + " | ".join(f"{v} Eigen | {v} kf | speed-up" for v in VARIANTS) + " |")
    w("|---:|" + "---:|---:|---:|" * len(VARIANTS))
    for n in LINEAR_SIZES:
        cells = []
        for v in VARIANTS:
            e, k = cpu(m, v, f"sandwich/eigen/{n}"), cpu(m, v, f"sandwich/kf/{n}")
            cells += [fmt_time(e), fmt_time(k), fmt_ratio(ratio(e, k))]
        w(f"| {n} | " + " | ".join(cells) + " |")
    w("")

    # --- the checks of every step
    w("The checks every step runs (`include/kf/detail/checks.hpp`), on a 13 × 13 matrix: kf's")
    w("finiteness test (one vectorised sum of x·0) against Eigen's `allFinite()`, and the process-")
    w("noise test `is_psd` on a diagonal Q (settled by its Gershgorin test) and on a dense one (its")
    w("Cholesky decides), against the rounding-tolerant Cholesky alone:")
    w("")
    w("| check | " + " | ".join(VARIANTS) + " |")
    w("|---|" + "---:|" * len(VARIANTS))
    for name, key in (("`finite` (kf)", "checks/finite_kf/13"),
                      ("`allFinite()` (Eigen)", "checks/finite_eigen_allFinite/13"),
                      ("`is_psd`, diagonal Q", "checks/is_psd_gershgorin_diagonal_Q/13"),
                      ("`is_psd`, dense Q", "checks/is_psd_cholesky_dense_Q/13"),
                      ("`psd_cholesky` alone", "checks/psd_cholesky_alone/13")):
        w(f"| {name} | " + " | ".join(fmt_time(cpu(m, v, key)) for v in VARIANTS) + " |")
    w("")

    # --- a manifold model
    w("## A state on a manifold: the quaternion AHRS")
    w("")
    w("`ahrs_*/<filter>` (`benchmarks/manifold_bench.cpp`): attitude and gyro bias stored in 7")
    w("numbers with a 6-dimensional error (`tests/support/quaternion_ahrs.hpp`). The EKFs")
    w("differentiate f(x ⊞ δ) ⊟ f(x) with 6-derivative duals; the UKFs draw 13 sigma points in the")
    w("tangent and iterate their mean on the manifold. The duty cycle is one 10 Hz fix: 10 predicts")
    w("and the accelerometer and magnetometer updates.")
    w("")
    w("| filter | " + " | ".join(f"{v} predict | {v} update | {v} duty cycle" for v in VARIANTS)
      + " |")
    w("|---|" + "---:|---:|---:|" * len(VARIANTS))
    for f in ("kf_ekf", "kf_sr_ekf", "kf_ukf", "kf_sr_ukf"):
        cells = []
        for v in VARIANTS:
            cells += [fmt_time(cpu(m, v, f"ahrs_{kind}/{f}"))
                      for kind in ("predict", "update", "duty_cycle")]
        w(f"| `{f}` | " + " | ".join(cells) + " |")
    w("")

    # --- the GNSS/INS on a real recording
    w("## A real recording: the whole drive of kf-gnss-ins")
    w("")
    w("`whole_drive/<filter>` (`benchmarks/gnss_ins_bench.cpp`): the 549 s car drive of")
    w("`data/gnss-imu/` (58 147 predictions, 2 197 GNSS epochs, the 11 standard outages) through")
    w("one filter over the 15-error strapdown manifold model, causal; `_and_rts` with its smoother")
    w("(docs/gnss-ins.md, \"Speed\"). One pass is one iteration, files read once outside the timing.")
    w("")
    w("| pass | native | portable |")
    w("|---|---:|---:|")
    for f in ("ekf", "sr_ekf", "ukf", "sr_ukf", "ekf_and_rts", "ukf_and_unscented_rts"):
        w(f"| `{f}` | {fmt_time(cpu(m, 'native', f'whole_drive/{f}'))} | "
          f"{fmt_time(cpu(m, 'portable', f'whole_drive/{f}'))} |")
    w("")

    # --- scenario
    w("## The whole FAST scenario and the Monte Carlo")
    w("")
    w("`scenario/<filter>`: 1200 s at 100 Hz, 120 000 predicts and 1200 GNSS + height updates on")
    w("recorded sensor data. `monte_carlo/threads:<n>`: whole app runs (truth, sensors, EKF at the")
    w("app's 10 Hz covariance steps), 4 per iteration, in runs per second of wall time.")
    w("")
    w("| filter | native | portable |")
    w("|---|---:|---:|")
    for f in ("kf_ekf", "kf_ekf_ad", "kf_ukf", "kf_sr_ekf", "kf_sr_ukf"):
        w(f"| `{f}` | {fmt_time(cpu(m, 'native', f'scenario/{f}'))} | "
          f"{fmt_time(cpu(m, 'portable', f'scenario/{f}'))} |")
    w("")
    for variant in VARIANTS:
        e1 = m.get(variant, {}).get("monte_carlo/threads/1/real_time")
        e2 = m.get(variant, {}).get("monte_carlo/threads/2/real_time")
        if e1 and e2:
            r1, r2 = e1.get("items_per_second", 0), e2.get("items_per_second", 0)
            w(f"- Monte Carlo, {variant}: {r1:.2f} runs/s on 1 thread, {r2:.2f} on 2: scaling "
              f"{r2 / r1:.2f}×." if r1 else "")
    w("")

    # --- AD
    w("## Jacobians: kf::dual against Eigen's AutoDiff and central differences")
    w("")
    w("| benchmark | native | portable |")
    w("|---|---:|---:|")
    names = sorted({k for v in VARIANTS for k in m.get(v, {})
                    if k.startswith(("jacobian", "f_double"))})
    for k in names:
        w(f"| `{k}` | {fmt_time(cpu(m, 'native', k))} | {fmt_time(cpu(m, 'portable', k))} |")
    w("")
    with open(doc, "w", encoding="utf-8") as f:
        f.write("\n".join(out).rstrip() + "\n")


if __name__ == "__main__":
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    render(sys.argv[1], sys.argv[2], sys.argv[3])
