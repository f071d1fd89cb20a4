#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""CTest checks of kf-hydrofoil (examples/hydrofoil/CMakeLists.txt runs them).

    app_test.py errors APP   every bad input: exit code 2, one line on stderr, nothing written
    app_test.py e2e APP      --runs 2 on FAST: summary.json has every key of spec Part C, the CSV
                             its 1 Hz rows, and the result does not depend on --threads
    app_test.py shards APP   a Monte Carlo and a sweep as one run and as shards merged: the same
                             files, byte for byte; every bad merge exits 2 and writes nothing
    app_test.py faults APP   GNSS outages of 30 s and 120 s: the filters coast (sigma grows) and
                             recover; a 500 m position jump: the NIS gate rejects every jumped fix
                             and the estimate stays put, without the gate it is pulled off; the
                             update counts of summary.json, also through shards; bad fault options
                             exit 2
"""

import csv
import json
import os
import re
import shutil
import signal
import struct
import subprocess
import sys
import tempfile
import time

PART_C_KEYS = [
    "scenario", "filter", "speed_log", "runs", "seed",
    "sigma_trim_deg_end", "sigma_height_m_end", "sigma_aoa_deg_end",
    "sigma_trim_deg_cruise", "sigma_height_m_cruise", "sigma_aoa_deg_cruise",
    "rms_trim_deg_cruise", "rms_height_m_cruise", "rms_aoa_deg_cruise",
    "nees_trim_cruise", "nees_height_cruise", "nees_aoa_cruise",
    "bias_error_end", "bias_sigma_end", "var_ratio_end", "requirements_met", "wall_time_s",
]
BIAS_KEYS = {"gyro_degph", "accx_mg", "accy_mg", "accz_mg"}
STATE_KEYS = {"dK", "dpsi", "dtheta", "dvN", "dvh", "dvE", "dphi", "dh", "dlambda",
              "bwz", "bWx", "bWy", "bWz"}

failures = []


# A progress line, as kf-hydrofoil writes one on stderr off a terminal (every tenth of the runs
# or every 30 s).
PROGRESS = re.compile(r"^kf-hydrofoil( shard \d+/\d+)?: \d+/\d+ runs \(\d+ %\), \d+ s"
                      r"(, about \d+ s left)?$")


def progress_lines(err):
    """The progress lines of stderr, or None if it holds anything else."""
    lines = [l for l in err.splitlines() if l.strip()]
    return lines if all(PROGRESS.match(l) for l in lines) else None


def progress_only(err):
    return progress_lines(err) is not None


def check(ok, what):
    if not ok:
        failures.append(what)
        print("FAIL:", what)


def run(app, args):
    p = subprocess.run([app] + args, capture_output=True, text=True, timeout=600)
    return p.returncode, p.stdout, p.stderr


def usage_errors(app, cases, out, created):
    """Each (args, expected) with --out `out`: exit code 2, `expected` in the one line of stderr,
    nothing on stdout, and the folder `created` (out or a parent of it) not created."""
    for args, expected in cases:
        rc, stdout, err = run(app, args + ["--out", out])
        what = " ".join(args)
        check(rc == 2, "%s: exit code %d, expected 2" % (what, rc))
        check(expected in err, "%s: stderr %r lacks %r" % (what, err, expected))
        check(len(err.strip().splitlines()) == 1, "%s: stderr is not one line: %r" % (what, err))
        check(stdout == "", "%s: stdout not empty: %r" % (what, stdout))
        check(not os.path.exists(created), "%s: created %s" % (what, out))


def errors(app):
    with tempfile.TemporaryDirectory() as tmp:
        plain_file = os.path.join(tmp, "file")
        with open(plain_file, "w") as f:
            f.write("not a folder\n")
        new = os.path.join(tmp, "new", "deeper")
        cases = [
            (["--bogus"], "--bogus"),
            (["--scenario", "warp"], "unknown scenario 'warp'"),
            (["--scenario", "const:abc"], "not a number"),
            (["--scenario", "const:0"], "constant speed must lie"),
            (["--scenario", "const:1e-300"], "constant speed must lie in [0.1, 30] m/s"),
            (["--scenario", "const:0.09"], "constant speed must lie in [0.1, 30] m/s"),
            (["--scenario", "const:31"], "constant speed must lie in [0.1, 30] m/s"),
            (["--filter", "kalman"], "unknown filter 'kalman'"),
            (["--filter", "ekf,nope"], "unknown filter 'nope'"),
            (["--runs", "0"], "--runs '0': use a whole number of runs from 1 to 100000"),
            (["--runs", "-2"], "--runs '-2'"),
            (["--runs", "many"], "--runs 'many': use a whole number"),
            (["--runs", ""], "--runs '': use a whole number"),
            (["--runs", "0x10"], "--runs '0x10'"),
            (["--runs", "1e3"], "--runs '1e3'"),
            (["--seed", "-1"], "--seed '-1'"),
            (["--seed", "0x10"], "--seed '0x10'"),
            (["--seed", "18446744073709551615", "--runs", "2"], "would pass 2^64 - 1 and wrap"),
            (["--threads", "-2"], "--threads '-2': use 0 for all cores"),
            (["--threads", "1024"], "--threads '1024': use 0 for all cores, or 1 to"),
            (["--threads", "two"], "--threads 'two'"),
            (["--sigma-hm", "1e300"], "--sigma-hm 1e+300: use a sigma from 0.001 to 1000 m"),
            (["--sigma-hm", "1e-320"], "--sigma-hm"),
            (["--scenaro", "fast"], "(did you mean --scenario?)"),
            (["--filter", ",", "--runs", "1"], "--filter: an empty name in the list"),
            (["--F", "lit"], "--F lit"),
            (["--F", "literal", "--filter", "all"], "--F literal"),
            (["--sigma-hm", "0"], "--sigma-hm"),
            (["--reading", "C"], "--reading C"),
            (["--sweep", "--scenario", "slow"], "excludes"),
            (["stray"], "stray"),
            (["--shard", "3/3", "--runs", "5"], "--shard 3/3: use i/n"),
            (["--shard", "-1/3", "--runs", "5"], "--shard -1/3: use i/n"),
            (["--shard", "+1/3", "--runs", "5"], "--shard +1/3: use i/n"),
            (["--shard", "1/0", "--runs", "5"], "--shard 1/0: use i/n"),
            (["--shard", "0/0", "--runs", "5"], "--shard 0/0: use i/n"),
            (["--shard", "a/b", "--runs", "5"], "--shard a/b: use i/n"),
            (["--shard", "1", "--runs", "5"], "--shard 1: use i/n"),
            (["--shard", "1/3/4", "--runs", "5"], "--shard 1/3/4: use i/n"),
            (["--shard", " 1/3", "--runs", "5"], "use i/n"),
            (["--shard", "1/3.0", "--runs", "5"], "--shard 1/3.0: use i/n"),
            (["--shard", "", "--runs", "5"], "--shard : use i/n"),
            (["--shard", "0/2"], "this Monte Carlo has 1 run, so at most 1 shard (see"),
            (["--shard", "0/6", "--runs", "5"], "this Monte Carlo has 5 runs, so at most 5 shards"),
            (["merge"], "merge: no shard folders given"),
            (["--runs", "3", "merge", "somewhere"], "--runs cannot be given with merge"),
            (["merge", "somewhere", "--runs", "3"], "--runs"),
            (["merge", os.path.join(tmp, "nowhere")], "no such folder"),
            (["merge", plain_file], "not a folder"),
            (["merge", tmp], "holds no shard.json"),
        ]
        usage_errors(app, cases, new, os.path.join(tmp, "new"))

        bad_out = [
            (os.path.join(plain_file, "sub"), "cannot create"),
            (plain_file, "not a folder"),
            ("/proc/kf-hydrofoil-test/out", "cannot create"),
        ]
        if os.geteuid() != 0:  # root writes everywhere: only an unprivileged user can test this
            locked = os.path.join(tmp, "locked")
            os.mkdir(locked, 0o555)
            bad_out.append((locked, "exists"))
            bad_out.append((os.path.join(locked, "sub"), "cannot create"))
        for folder, expected in bad_out:
            rc, out, err = run(app, ["--runs", "1", "--out", folder])
            check(rc == 2, "--out %s: exit code %d, expected 2" % (folder, rc))
            check(expected in err, "--out %s: stderr %r lacks %r" % (folder, err, expected))
            check(len(err.strip().splitlines()) == 1, "--out %s: stderr not one line" % folder)
        left = sorted(os.listdir(tmp))
        check(left in (["file"], ["file", "locked"]), "left behind in the temp folder: %s" % left)
        if "locked" in left:
            check(os.listdir(os.path.join(tmp, "locked")) == [], "left behind in locked/")

        rc, out, err = run(app, ["--help"])
        check(rc == 0 and "--scenario" in out and err == "", "--help: exit %d" % rc)
        check("--shard" in out and "merge" in out, "--help lacks --shard or merge")
        rc, out, err = run(app, ["merge", "--help"])
        check(rc == 0 and "--out" in out and err == "", "merge --help: exit %d" % rc)
        rc, out, err = run(app, ["--out", new, "merge", "somewhere"])
        check(rc == 2 and "give --out after merge" in err, "--out before merge: %d %r" % (rc, err))


def comparable(summary):
    """The results without the wall times (the only keys allowed to differ between runs)."""
    res = []
    for r in summary["results"]:
        res.append({k: v for k, v in r.items() if not k.startswith("wall_time")})
    return res


def check_legend(summary):
    """Every key of every result, and every state and bias key, is explained by the legend."""
    legend = summary.get("legend")
    check(isinstance(legend, dict), "summary.json has no legend")
    if not isinstance(legend, dict):
        return
    patterns = []
    for key in legend:
        for name in key.split(", "):
            patterns.append(re.compile("^" + re.sub(r"<[a-z]+>", "[a-z]+", re.escape(name)
                                                    .replace("\\<", "<").replace("\\>", ">"))
                                       + "$"))
    for r in summary["results"]:
        for key in r:
            check(any(p.match(key) for p in patterns), "the legend does not explain %r" % key)
        for key in list(r["states_cruise"]) + list(r["var_ratio_end"]):
            check(key in legend["error states"], "the legend lacks the error state %r" % key)
        for key in list(r["bias_error_end"]) + list(r["bias_sigma_end"]):
            check(key in legend["biases"], "the legend lacks the bias %r" % key)


def e2e(app):
    with tempfile.TemporaryDirectory() as tmp:
        a, b = os.path.join(tmp, "a"), os.path.join(tmp, "b")
        args = ["--scenario", "fast", "--filter", "article", "--runs", "2"]
        rc, out, err = run(app, args + ["--threads", "2", "--out", a])
        check(rc == 0, "run 1: exit code %d, stderr %r" % (rc, err))
        # Off a terminal the progress comes as lines: one per tenth of the 2 runs, the last at 100 %.
        lines = progress_lines(err)
        check(lines is not None and len(lines) == 2 and "2/2 runs (100 %)" in lines[-1],
              "run 1: stderr is not the progress lines of 2 runs: %r" % err)
        check("article" in out and "required" in out, "run 1: no result table on stdout")
        check(sorted(os.listdir(a)) == ["summary.json", "timeseries_article.csv"],
              "run 1: files %s" % sorted(os.listdir(a)))
        with open(os.path.join(a, "summary.json")) as f:
            s = json.load(f)
        check(len(s["results"]) == 1, "one result per filter")
        r = s["results"][0]
        for k in PART_C_KEYS:
            check(k in r, "summary.json results[0] lacks %s" % k)
        check(r.get("filter") == "article" and r.get("scenario") == "fast", "filter/scenario")
        check(r.get("runs") == 2 and r.get("seed") == 1 and r.get("speed_log") is False, "runs/seed")
        check(set(r.get("bias_error_end", {})) == BIAS_KEYS, "bias_error_end keys")
        check(set(r.get("bias_sigma_end", {})) == BIAS_KEYS, "bias_sigma_end keys")
        check(set(r.get("var_ratio_end", {})) == STATE_KEYS, "var_ratio_end keys")
        check(set(r.get("requirements_met", {})) == {"trim", "aoa", "height"}, "requirements_met")
        check_legend(s)
        for k in ("sigma_trim_deg_cruise", "sigma_aoa_deg_cruise", "sigma_height_m_cruise"):
            check(0 < r.get(k, -1) < 1, "%s = %s out of (0, 1)" % (k, r.get(k)))
        for k in ("nees_trim_cruise", "nees_aoa_cruise", "nees_height_cruise"):
            check(0 < r.get(k, -1) < 10, "%s = %s out of (0, 10)" % (k, r.get(k)))
        with open(os.path.join(a, "timeseries_article.csv"), newline="") as f:
            rows = list(csv.reader(f))
        check(len(rows) == 1201, "CSV has %d rows, expected header + 1200" % len(rows))
        for col in ("t_s", "trim_sigma_deg", "height_est_m", "aoa_true_deg", "var_ratio_bWz",
                    "bias_est_gyro_degph", "bias_true_accz_mg", "err_dK_deg", "sigma_dh_m"):
            check(col in rows[0], "CSV lacks column %s" % col)
        check(all(len(row) == len(rows[0]) for row in rows), "CSV rows of unequal length")

        rc, out, err = run(app, args + ["--threads", "1", "--out", b])
        check(rc == 0, "run 2: exit code %d" % rc)
        with open(os.path.join(b, "summary.json")) as f:
            s1 = json.load(f)
        check(comparable(s) == comparable(s1), "--threads 1 and 2 give different summaries")
        with open(os.path.join(b, "timeseries_article.csv"), newline="") as f:
            check(list(csv.reader(f)) == rows, "--threads 1 and 2 give different CSVs")

        # The folder is one unit: an existing --out is refused without --force and left as it
        # was; with --force it is replaced as a whole, so an older run's file does not stay beside
        # the new summary.json (the old app wrote into the folder and left it there).
        with open(os.path.join(b, "timeseries_ekf.csv"), "w") as f:
            f.write("an older run's time series\n")
        files_before = sorted(os.listdir(b))
        summary_before = read(os.path.join(b, "summary.json"))
        rc, out, err = run(app, args + ["--out", b])
        check(rc == 2 and "--force" in err and len(err.strip().splitlines()) == 1 and out == "",
              "an existing --out without --force: exit %d, stderr %r" % (rc, err))
        check(sorted(os.listdir(b)) == files_before and
              read(os.path.join(b, "summary.json")) == summary_before,
              "the refused run changed the folder")
        rc, out, err = run(app, args + ["--force", "--out", b])
        check(rc == 0, "--force: exit code %d, stderr %r" % (rc, err))
        check(sorted(os.listdir(b)) == ["summary.json", "timeseries_article.csv"],
              "--force: the folder holds %s (an older run's file kept?)" % sorted(os.listdir(b)))
        check(not [n for n in os.listdir(tmp) if ".staging." in n],
              "a staging folder left beside the results: %s" % os.listdir(tmp))

        # Every signal that ends a run cleans up the same way (SIGHUP: a closed ssh session;
        # SIGPIPE: a closed pipe): exit code 130, one line, no folder left, and no staging folder
        # unless runs had finished: then it holds their journal, and the line says --resume.
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP, signal.SIGPIPE):
            target = os.path.join(tmp, "signalled")
            p = subprocess.Popen([app, "--scenario", "fast", "--filter", "all", "--runs", "20",
                                  "--out", target], stdout=subprocess.PIPE,
                                 stderr=subprocess.PIPE, text=True)
            # The run is under way once its staging folder exists (the handlers follow at once).
            deadline = time.time() + 60
            while time.time() < deadline and p.poll() is None and \
                    not [n for n in os.listdir(tmp) if n.startswith(".signalled.staging.")]:
                time.sleep(0.01)
            time.sleep(0.2)
            p.send_signal(sig)
            _, err = p.communicate(timeout=300)
            name = signal.Signals(sig).name
            check(p.returncode == 130 and "interrupted" in err,
                  "%s: exit code %d, stderr %r" % (name, p.returncode, err[-300:]))
            left = [n for n in os.listdir(tmp) if n.startswith(".signalled")]
            if "--resume" in err:
                check(len(left) == 1 and
                      os.path.isfile(os.path.join(tmp, left[0], "journal.jsonl")),
                      "%s: says --resume but left %s" % (name, sorted(os.listdir(tmp))))
                shutil.rmtree(os.path.join(tmp, left[0]))
                left = []
            check(not os.path.exists(target) and not left,
                  "%s: left behind %s" % (name, sorted(os.listdir(tmp))))

        # --budget: budget.json splits the trim, height and AoA variance at the end of cruise
        # into sources whose shares sum to 1.
        c = os.path.join(tmp, "c")
        rc, out, err = run(app, args + ["--budget", "--out", c])
        check(rc == 0, "--budget: exit code %d, stderr %r" % (rc, err))
        check("error budget at t = 1080 s" in out, "--budget: no budget table on stdout")
        check(sorted(os.listdir(c)) == ["budget.json", "summary.json", "timeseries_article.csv"],
              "--budget: files %s" % sorted(os.listdir(c)))
        with open(os.path.join(c, "budget.json")) as f:
            budget = json.load(f)
        check(budget["t"] == 1080 and budget["sum_vs_total"] < 1e-12, "budget t and sum")
        names = [o["name"] for o in budget["outputs"]]
        check(names == ["trim", "height", "angle of attack"], "budget outputs %s" % names)
        for o in budget["outputs"]:
            shares = sum(src["share"] for src in o["sources"])
            check(abs(shares - 1) < 1e-9, "%s: shares sum to %r" % (o["name"], shares))
        # (That its totals are the article filter's P along the truth is hydrofoil_test's.)
        for o in budget["outputs"]:
            check(0 < o["sigma"] < 1, "%s: budget sigma %r out of (0, 1)" % (o["name"], o["sigma"]))
        rc, out, err = run(app, args + ["--budget", "--shard", "0/2", "--out", c + "x"])
        check(rc == 2 and "--budget" in err, "--budget with --shard: exit %d, %r" % (rc, err))
        check(not os.path.exists(c + "x"), "--budget with --shard created its folder")


# The keys that differ between any two invocations with the same options: who ran and how long.
VOLATILE = re.compile(r'^ *"(command|wall_time_s|wall_time_per_run_s)": .*$\n', re.M)


def read(path, mode="r"):
    with open(path, mode) as f:
        return f.read()


def table(stdout):
    """The result table of stdout: from its title to the line before 'wrote ...'."""
    lines = stdout.splitlines()
    first = next((i for i, l in enumerate(lines) if l.startswith(("Cruise", "Speed sweep"))), 0)
    end = next((i for i, l in enumerate(lines) if l.startswith("wrote ")), len(lines))
    return lines[first:end]


def campaign(app, tmp, label, args, n, shard_threads):
    """Runs `args` on one machine and as n shards (shard i with shard_threads[i] threads), merges
    the shards in reverse order and checks that the merge wrote the single run's files."""
    single = os.path.join(tmp, label + "-single")
    rc, out_single, err = run(app, args + ["--threads", str(max(shard_threads)), "--out", single])
    check(rc == 0 and progress_only(err), "%s single: exit %d, stderr %r" % (label, rc, err))
    dirs = []
    for i in range(n):
        d = os.path.join(tmp, "%s-shard%d" % (label, i))
        rc, out, err = run(app, args + ["--shard", "%d/%d" % (i, n),
                                        "--threads", str(shard_threads[i]), "--out", d])
        check(rc == 0 and progress_only(err), "%s shard %d/%d: exit %d, stderr %r" % (label, i, n, rc, err))
        check("shard %d/%d" % (i, n) in out and "Cruise" not in out,
              "%s shard %d/%d: stdout %r" % (label, i, n, out))
        dirs.append(d)
    merged = os.path.join(tmp, label + "-merged")
    rc, out_merged, err = run(app, ["merge"] + dirs[::-1] + ["--out", merged])
    check(rc == 0 and progress_only(err), "%s merge: exit %d, stderr %r" % (label, rc, err))
    check("merged from %d shards" % n in out_merged, "%s merge: stdout %r" % (label, out_merged))
    check(table(out_merged) == table(out_single) and table(out_single),
          "%s: the merge prints another table than the single run" % label)

    files = sorted(os.listdir(single))
    check(sorted(os.listdir(merged)) == files,
          "%s: merged files %s, single %s" % (label, sorted(os.listdir(merged)), files))
    shard_csvs = sorted(f for d in dirs for f in os.listdir(d) if f.endswith(".csv"))
    check(shard_csvs == sorted(f for f in files if f.endswith(".csv")),
          "%s: the shards wrote the time series %s" % (label, shard_csvs))
    for f in files:
        if f == "summary.json":
            continue
        check(read(os.path.join(single, f), "rb") == read(os.path.join(merged, f), "rb"),
              "%s: %s differs between the single run and the merge" % (label, f))
    a = read(os.path.join(single, "summary.json"))
    b = read(os.path.join(merged, "summary.json"))
    check(VOLATILE.sub("", a) == VOLATILE.sub("", b),
          "%s: summary.json differs between the single run and the merge beyond the wall times "
          "and the command" % label)
    check(len(VOLATILE.findall(a)) == len(VOLATILE.findall(b)) > 2,
          "%s: summary.json keys of the wall times and the command differ" % label)
    # A result's wall time is the sum of its runs' in run order, taken from the shard records.
    records = []
    for d in dirs:
        s = json.loads(read(os.path.join(d, "shard.json")))
        records += s["records"]
    records.sort(key=lambda r: (r["case"], r["run"]))
    results = json.loads(b)["results"]
    for c, r in enumerate(results):
        total = 0.0
        for rec in records:
            if rec["case"] == c:
                total += rec["wall_s"]
        check(r["wall_time_s"] == total, "%s: case %d wall_time_s %r, the shards' runs %r"
              % (label, c, r["wall_time_s"], total))
    check(json.loads(b)["command"].split()[1] == "merge", "%s: merged command" % label)
    return single, dirs


def interrupt_after_runs(app, args, runs_done):
    """Starts `args`, sends SIGINT once the progress lines say `runs_done` runs finished, and
    returns (exit code, stderr)."""
    p = subprocess.Popen([app] + args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    seen = ""
    deadline = time.time() + 300
    while time.time() < deadline:
        line = p.stderr.readline()
        if not line:
            break
        seen += line
        m = re.search(r"(\d+)/(\d+) runs", line)
        if m and int(m.group(1)) >= runs_done:
            p.send_signal(signal.SIGINT)
            break
    _, rest = p.communicate(timeout=300)
    return p.returncode, seen + rest


def check_resumed_like_whole(tmp, target, whole, label):
    """The folder a --resume committed holds the files of the uninterrupted run `whole`, its time
    series byte for byte, and no staging folder of `target` is left."""
    check(sorted(os.listdir(target)) == sorted(os.listdir(whole)),
          "%s: files %s, whole %s" % (label, sorted(os.listdir(target)), sorted(os.listdir(whole))))
    staging = "." + os.path.basename(target) + "."
    check(not [n for n in os.listdir(tmp) if n.startswith(staging)], "%s: staging left" % label)
    for f in os.listdir(whole):
        if f.endswith(".csv"):
            check(read(os.path.join(target, f), "rb") == read(os.path.join(whole, f), "rb"),
                  "%s: %s differs from the uninterrupted run's" % (label, f))


def resume(app, tmp):
    """A campaign interrupted after some runs keeps them (a journal in its staging folder), and
    --resume finishes it with the summary of the campaign that was not interrupted."""
    args = ["--scenario", "fast", "--filter", "article,ekf", "--runs", "6", "--threads", "1"]
    whole = os.path.join(tmp, "resume-whole")
    rc, _, err = run(app, args + ["--out", whole])
    check(rc == 0, "the whole campaign: exit %d %r" % (rc, err))
    target = os.path.join(tmp, "resumed")
    rc, err = interrupt_after_runs(app, args + ["--out", target], 3)
    check(rc == 130 and "--resume " + target in err,
          "interrupted campaign: exit %d, stderr %r" % (rc, err[-400:]))
    kept = [n for n in os.listdir(tmp) if n.startswith(".resumed.staging.")]
    check(len(kept) == 1 and not os.path.exists(target), "kept %s" % sorted(os.listdir(tmp)))
    journal = read(os.path.join(tmp, kept[0], "journal.jsonl")).splitlines()
    check(len(journal) >= 4, "the journal holds %d lines" % len(journal))
    # Other options with --resume, or nothing to resume: refused.
    rc, _, err = run(app, ["--resume", target, "--runs", "3"])
    check(rc == 2 and "--runs cannot be given with --resume" in err, "--resume --runs: %r" % err)
    rc, _, err = run(app, ["--resume", os.path.join(tmp, "never-ran")])
    check(rc == 2 and "no interrupted run" in err, "--resume of nothing: %r" % err)
    # A damaged line before the last is refused, naming it; a torn last line is dropped.
    jpath = os.path.join(tmp, kept[0], "journal.jsonl")
    good = read(jpath)
    with open(jpath, "w") as f:
        f.write(good.replace('"n_cruise":', '"n_cruise":1', 1))
    rc, _, err = run(app, ["--resume", target])
    check(rc == 2 and "journal.jsonl:2: its record does not match its checksum" in err,
          "--resume of an edited journal: exit %d %r" % (rc, err))
    with open(jpath, "w") as f:
        f.write(good + good.splitlines(True)[-1][:50])  # a line cut short by a kill
    rc, out, err = run(app, ["--resume", target, "--threads", "2"])
    check(rc == 0 and "torn last line dropped" in err and "resumed with" in out,
          "--resume: exit %d, stdout %r, stderr %r" % (rc, out[-300:], err[-300:]))
    check_resumed_like_whole(tmp, target, whole, "resume")
    a = json.loads(read(os.path.join(whole, "summary.json")))
    b = json.loads(read(os.path.join(target, "summary.json")))
    check(comparable(a) == comparable(b),
          "the resumed summary differs from the whole campaign's beyond its wall times")


def resume_shard(app, tmp):
    """A shard interrupted after some runs keeps them too, and --resume writes the shard.json (and
    time series) of the shard that was not interrupted."""
    args = ["--scenario", "fast", "--filter", "article,ekf", "--runs", "6", "--threads", "1",
            "--shard", "1/2"]
    whole = os.path.join(tmp, "shard-whole")
    rc, _, err = run(app, args + ["--out", whole])
    check(rc == 0, "the whole shard: exit %d %r" % (rc, err))
    target = os.path.join(tmp, "shard-resumed")
    rc, err = interrupt_after_runs(app, args + ["--out", target], 2)
    check(rc == 130 and "of shard 1/2 finished" in err and "--resume " + target in err
          and "continues the shard" in err,
          "interrupted shard: exit %d, stderr %r" % (rc, err[-400:]))
    kept = [n for n in os.listdir(tmp) if n.startswith(".shard-resumed.staging.")]
    check(len(kept) == 1 and not os.path.exists(target), "kept %s" % sorted(os.listdir(tmp)))
    if len(kept) != 1:
        return
    journal = read(os.path.join(tmp, kept[0], "journal.jsonl")).splitlines()
    check(len(journal) >= 3 and json.loads(journal[0])["shard"] == {"index": 1, "count": 2},
          "the shard's journal: %r" % journal[:1])
    rc, out, err = run(app, ["--resume", target])
    check(rc == 0 and "of shard 1/2 from" in err and "shard 1/2" in out,
          "--resume of a shard: exit %d, stdout %r, stderr %r" % (rc, out[-300:], err[-300:]))
    check_resumed_like_whole(tmp, target, whole, "resumed shard")
    a = json.loads(read(os.path.join(whole, "shard.json")))
    b = json.loads(read(os.path.join(target, "shard.json")))
    for key in ("options", "shard", "jobs", "timeseries"):
        check(key in a and a.get(key) == b.get(key),
              "the resumed shard's %s differs from the whole shard's" % key)
    # Every record the same but its wall time (the journaled runs keep the one they had).
    strip = lambda records: [{k: v for k, v in r.items() if k != "wall_s"} for r in records]
    check(len(a["records"]) == 6 and strip(a["records"]) == strip(b["records"]),
          "the resumed shard's records differ from the whole shard's beyond their wall times")


def shards(app):
    with tempfile.TemporaryDirectory() as tmp:
        resume(app, tmp)
        resume_shard(app, tmp)
        fast = ["--scenario", "fast", "--filter", "article,ekf", "--runs", "4"]
        single, dirs = campaign(app, tmp, "fast", fast, 3, [2, 1, 2])
        campaign(app, tmp, "sweep", ["--sweep", "--filter", "ekf"], 4, [1, 2, 1, 1])

        # Bad merges: exit 2, one line, nothing written.
        def bad(name, fix):
            d = os.path.join(tmp, name)
            shutil.copytree(dirs[2], d)
            fix(d)
            return d

        def set_key(key, value):
            def fix(d):
                s = read(os.path.join(d, "shard.json"))
                s = re.sub(r'^  "%s": .*,$' % key, '  "%s": %s,' % (key, value), s, flags=re.M)
                with open(os.path.join(d, "shard.json"), "w") as f:
                    f.write(s)
            return fix

        def truncate(d):
            s = read(os.path.join(d, "shard.json"))
            with open(os.path.join(d, "shard.json"), "w") as f:
                f.write(s[:len(s) // 2])

        def drop_record(d):
            lines = read(os.path.join(d, "shard.json")).splitlines(True)
            first = next(i for i, l in enumerate(lines) if l.startswith('    {"case"'))
            del lines[first]
            with open(os.path.join(d, "shard.json"), "w") as f:
                f.writelines(lines)

        def seed2(d):
            shutil.rmtree(d)
            rc, _, err = run(app, ["--scenario", "fast", "--filter", "article,ekf", "--runs", "4",
                                   "--seed", "2", "--shard", "2/3", "--out", d])
            check(rc == 0, "shard with --seed 2: exit %d %r" % (rc, err))

        def half(d):
            shutil.rmtree(d)
            rc, _, err = run(app, fast + ["--shard", "1/2", "--out", d])
            check(rc == 0, "shard 1/2: exit %d %r" % (rc, err))

        # Doubles written as the hex strings of their bits (as shard.json writes NaN and
        # infinities) read back to the same bits: the merge is still the single run.
        def hexed(d):
            lines = read(os.path.join(d, "shard.json")).splitlines(True)
            i = next(i for i, l in enumerate(lines) if l.startswith('    {"case"'))
            comma = lines[i].rstrip().endswith(",")
            rec = json.loads(lines[i].strip().rstrip(","))
            rec["trim"] = ["0x%016x" % struct.unpack("<Q", struct.pack("<d", v))[0]
                           for v in rec["trim"]]
            lines[i] = "    " + json.dumps(rec, separators=(",", ":")) + (",\n" if comma else "\n")
            with open(os.path.join(d, "shard.json"), "w") as f:
                f.writelines(lines)

        merged = os.path.join(tmp, "merged-hex")
        rc, _, err = run(app, ["merge", dirs[0], dirs[1], bad("hexed", hexed), "--out", merged])
        check(rc == 0, "merge with hex doubles: exit %d %r" % (rc, err))
        check(rc == 0 and VOLATILE.sub("", read(os.path.join(merged, "summary.json"))) ==
              VOLATILE.sub("", read(os.path.join(single, "summary.json"))),
              "merge with hex doubles: another summary")

        def bad_hex(d):
            s = read(os.path.join(d, "shard.json"))
            with open(os.path.join(d, "shard.json"), "w") as f:
                f.write(re.sub(r'"trim":\[[^,]*,', '"trim":["0xzz",', s, count=1))

        # Every record and every CSV is vouched for by shard.json's checksums (records_fnv1a64,
        # and per time series its bytes and fnv1a64): an edited value, a NaN, a truncated,
        # replaced or linked CSV is refused, naming the shard and the file.
        def edit_record(edit):
            def fix(d):
                lines = read(os.path.join(d, "shard.json")).splitlines(True)
                i = next(i for i, l in enumerate(lines) if l.startswith('    {"case"'))
                comma = lines[i].rstrip().endswith(",")
                rec = json.loads(lines[i].strip().rstrip(","))
                edit(rec)
                lines[i] = "    " + json.dumps(rec, separators=(",", ":")) + (",\n" if comma else "\n")
                with open(os.path.join(d, "shard.json"), "w") as f:
                    f.writelines(lines)
            return fix

        def times_1000(rec):
            rec["height"][1] *= 1000

        def nan(rec):
            rec["aoa"][2] = "0x7ff8000000000000"

        csv_holder = next(d for d in dirs if any(f.endswith(".csv") for f in os.listdir(d)))
        others = [d for d in dirs if d != csv_holder]

        def bad_csv(name, fix):
            d = os.path.join(tmp, name)
            shutil.copytree(csv_holder, d)
            csv = sorted(f for f in os.listdir(d) if f.endswith(".csv"))[0]
            fix(os.path.join(d, csv))
            return others + [d]

        def truncate_csv(path):
            data = read(path, "rb")
            with open(path, "wb") as f:
                f.write(data[:len(data) - 100])

        def garbage_csv(path):
            with open(path, "w") as f:
                f.write("garbage")

        def flip_one_byte(path):
            data = bytearray(read(path, "rb"))
            k = data.index(b"\n") + 5
            data[k] = ord("7") if data[k] != ord("7") else ord("8")
            with open(path, "wb") as f:
                f.write(bytes(data))

        elsewhere = os.path.join(tmp, "elsewhere.csv")

        def symlinked_csv(path):
            shutil.copyfile(path, elsewhere)
            os.remove(path)
            os.symlink(elsewhere, path)

        other_campaign = os.path.join(tmp, "other-campaign")
        rc, _, err = run(app, fast + ["--seed", "2", "--shard", "0/3", "--out", other_campaign])
        check(rc == 0, "shard 0/3 with --seed 2: exit %d %r" % (rc, err))

        def from_other_campaign(path):
            shutil.copyfile(os.path.join(other_campaign, os.path.basename(path)), path)

        copy1 = os.path.join(tmp, "copy1")
        shutil.copytree(dirs[1], copy1)
        no_csv = os.path.join(tmp, "no-csv")
        shutil.copytree(csv_holder, no_csv)
        for f in os.listdir(no_csv):
            if f.endswith(".csv"):
                os.remove(os.path.join(no_csv, f))
        out = os.path.join(tmp, "merged-bad", "deeper")
        cases = [
            ([dirs[0], dirs[1]], "shard 2/3 is missing"),
            ([dirs[0]], "shards 1/3, 2/3 are missing"),
            (dirs + [dirs[1]], "shard 1/3 is given twice"),
            ([dirs[0], dirs[1], copy1, dirs[2]], "shard 1/3 is given twice"),
            ([dirs[0], dirs[1], bad("seed2", seed2)], "different options (--seed 1 against --seed 2)"),
            ([dirs[0], bad("half", half), dirs[2]], "share n"),
            ([dirs[0], dirs[1], dirs[2], single], "holds no shard.json"),
            ([dirs[0], dirs[1], bad("truncated", truncate)], "not a shard file"),
            ([dirs[0], dirs[1], bad("build", set_key("build", '"kf 0.0.1"'))], "another build"),
            ([dirs[0], dirs[1], bad("format", set_key("format", "99"))], "not a shard file of"),
            ([dirs[0], dirs[1], bad("jobs", set_key("jobs", "9"))], "malformed shard file"),
            ([dirs[0], dirs[1], bad("dropped", drop_record)], "malformed shard file"),
            ([dirs[0], dirs[1], bad("bad-hex", bad_hex)], "'0xzz' is not a number"),
            (others + [no_csv], "timeseries_"),
            ([dirs[0], dirs[1], bad("threads", set_key("threads", "-1"))],
             "'threads' is -1, not a whole number in 1 ... 65536"),
            ([dirs[0], dirs[1], bad("jobs-text", set_key("jobs", '"12"'))], "'jobs' is \"12\""),
            ([dirs[0], dirs[1], bad("wall", set_key("wall_time_s", "-1"))], "'wall_time_s' is -1"),
            ([dirs[0], dirs[1], bad("x1000", edit_record(times_1000))],
             "shard.json (shard 2/3): its records do not match the checksum it wrote"),
            ([dirs[0], dirs[1], bad("nan", edit_record(nan))], "holds a non-finite 'aoa[2]'"),
            ([dirs[0], dirs[1], bad("checksum", set_key("records_fnv1a64", '"0123456789abcdef"'))],
             "its records do not match the checksum it wrote"),
            ([dirs[0], dirs[1], bad("no-checksum", set_key("records_fnv1a64", '"x"'))],
             "not a checksum"),
            (bad_csv("csv-truncated", truncate_csv), "bytes, the shard wrote"),
            (bad_csv("csv-garbage", garbage_csv), "holds 7 bytes, the shard wrote"),
            (bad_csv("csv-one-byte", flip_one_byte), "does not match the checksum the shard wrote"),
            (bad_csv("csv-other-campaign", from_other_campaign), "the shard wrote"),
            (bad_csv("csv-symlink", symlinked_csv), "is a symbolic link"),
        ]
        for shard_dirs, expected in cases:
            rc, stdout, err = run(app, ["merge"] + shard_dirs + ["--out", out])
            what = "merge " + " ".join(os.path.basename(d) for d in shard_dirs)
            check(rc == 2, "%s: exit code %d, expected 2" % (what, rc))
            check(expected in err, "%s: stderr %r lacks %r" % (what, err, expected))
            check(len(err.strip().splitlines()) == 1, "%s: stderr is not one line: %r" % (what, err))
            check(stdout == "", "%s: stdout not empty: %r" % (what, stdout))
            check(not os.path.exists(os.path.dirname(out)), "%s: created %s" % (what, out))


def read_timeseries(folder, filt):
    """The columns of timeseries_<filt>.csv as lists of floats, by header name."""
    with open(os.path.join(folder, "timeseries_%s.csv" % filt), newline="") as f:
        rows = list(csv.reader(f))
    return {name: [float(r[i]) for r in rows[1:]] for i, name in enumerate(rows[0])}


FILTERS = ["article", "ekf", "ukf", "sr-ekf", "sr-ukf"]
# The sigmas the outage test follows (CSV columns) and the errors checked against them.
COASTING = ["trim_sigma_deg", "sigma_dphi_m", "sigma_dlambda_m", "sigma_dvN_mps", "sigma_dvE_mps"]
ERRORS = [("trim", "trim_sigma_deg"), ("height", "height_sigma_m"), ("err_dphi_m", "sigma_dphi_m"),
          ("err_dlambda_m", "sigma_dlambda_m")]


def error_of(ts, key, i):
    """The actual error of epoch i: a CSV err_ column, or estimate − truth of trim or height."""
    if key.startswith("err_"):
        return ts[key][i]
    unit = "deg" if key == "trim" else "m"
    return ts["%s_est_%s" % (key, unit)][i] - ts["%s_true_%s" % (key, unit)][i]


def summary_results(folder):
    with open(os.path.join(folder, "summary.json")) as f:
        return {r["filter"]: r for r in json.load(f)["results"]}


def outages(app, tmp):
    """(a) 30 s and 120 s outages in straight cruise (the legs 120-300 s and 360-540 s of FAST),
    each filter against its own fault-free run: the sigmas grow while it coasts on the INS, the
    height's stays (the pseudo-measurement goes on), they come back after the outage and the
    errors stay within 4 sigma throughout."""
    ref, out = os.path.join(tmp, "reference"), os.path.join(tmp, "outages")
    rc, _, err = run(app, ["--filter", "all", "--out", ref])
    check(rc == 0, "fault-free run: exit %d %r" % (rc, err))
    rc, stdout, err = run(app, ["--filter", "all", "--gnss-outage", "200:30", "--gnss-outage",
                                "400:120", "--out", out])
    check(rc == 0, "outage run: exit %d %r" % (rc, err))
    check("GNSS outage 200:30, GNSS outage 400:120" in stdout and "outage |" in stdout,
          "outage run: stdout lacks the outages or the update table: %r" % stdout)
    results = summary_results(out)
    # For the 30 s and 120 s outage: the least growth of each sigma by the last epoch of the
    # outage (x reference), and the time after the outage by which each is back within 10 %.
    windows = [(200, 30, {"trim_sigma_deg": 1.08, "sigma_dphi_m": 1.2, "sigma_dlambda_m": 1.1,
                          "sigma_dvN_mps": 1.5, "sigma_dvE_mps": 1.5},
                {"trim_sigma_deg": 10, "sigma_dphi_m": 100, "sigma_dlambda_m": 100,
                 "sigma_dvN_mps": 60, "sigma_dvE_mps": 60}),
               (400, 120, {"trim_sigma_deg": 1.25, "sigma_dphi_m": 3.0, "sigma_dlambda_m": 2.5,
                           "sigma_dvN_mps": 3.0, "sigma_dvE_mps": 3.0},
                {"trim_sigma_deg": 10, "sigma_dphi_m": 240, "sigma_dlambda_m": 240,
                 "sigma_dvN_mps": 60, "sigma_dvE_mps": 60})]
    for f in FILTERS:
        r = results[f]["updates"]
        check(r["gnss"]["skipped_by_outage"]["total"] == 150 and
              r["gnss"]["attempted"]["total"] == 1050 and
              r["gnss"]["accepted"]["total"] == 1050 and
              r["height_alone"]["attempted"]["total"] == 150 and
              r["height_alone"]["accepted"]["total"] == 150,
              "%s: outage counts %s" % (f, json.dumps(r)))
        a, b = read_timeseries(ref, f), read_timeseries(out, f)
        t = b["t_s"]
        check(t == a["t_s"], "%s: the outage run has other epochs" % f)
        for start, length, growth, recovery in windows:
            first, end = t.index(start), t.index(start + length)  # end: the first epoch after
            for col, least in growth.items():
                ratio = b[col][end - 1] / a[col][end - 1]
                check(ratio >= least, "%s, %d s outage: %s grew x%.2f by its end, expected >= x%g"
                      % (f, length, col, ratio, least))
                back = next((t[i] - t[end] for i in range(end, len(t))
                             if b[col][i] <= 1.1 * a[col][i]), None)
                check(back is not None and back <= recovery[col],
                      "%s, %d s outage: %s back within 10 %% of the fault-free sigma after %s s, "
                      "expected <= %d s" % (f, length, col, back, recovery[col]))
            worst = max(abs(b["height_sigma_m"][i] / a["height_sigma_m"][i] - 1)
                        for i in range(first, end))
            check(worst < 0.02, "%s, %d s outage: the height sigma moved %.1f %% (the "
                  "pseudo-measurement goes on)" % (f, length, 100 * worst))
            for key, sigma in ERRORS:
                span = range(first, min(len(t), end + 240))
                k = max(span, key=lambda i: abs(error_of(b, key, i)) / b[sigma][i])
                check(abs(error_of(b, key, k)) <= 4 * b[sigma][k],
                      "%s, %d s outage: %s error %.4g at %g s is beyond 4 sigma (%.4g)"
                      % (f, length, key, error_of(b, key, k), t[k], b[sigma][k]))


JUMP = ["--gnss-jump", "680:60:500"]  # 500 m north at 680-739 s, the straight leg 660-800 s


def jump(app, tmp):
    """(b) A 500 m jump of the position fixes: with the gate every jumped fix is rejected and the
    latitude error stays small; without it the estimate follows the jump."""
    gated, free = os.path.join(tmp, "jump-gate"), os.path.join(tmp, "jump")
    rc, stdout, err = run(app, ["--filter", "all", "--gate", "0.999"] + JUMP + ["--out", gated])
    check(rc == 0 and progress_only(err), "jump with the gate: exit %d %r" % (rc, err))
    check("GNSS jump 680:60:500, NIS gate 0.999" in stdout, "jump run: stdout %r" % stdout)
    rc, _, err = run(app, ["--filter", "all"] + JUMP + ["--out", free])
    check(rc == 0 and progress_only(err), "jump without the gate: exit %d %r" % (rc, err))
    with_gate, without = summary_results(gated), summary_results(free)
    for f in FILTERS:
        g, n = with_gate[f]["updates"]["gnss"], without[f]["updates"]["gnss"]
        check(g["jumped"]["total"] == 60 and g["jumped_rejected_by_gate"]["total"] == 60,
              "%s: %s of the 60 jumped fixes rejected" % (f, g["jumped_rejected_by_gate"]))
        # The gate at 0.999 also rejects about 1 in 1000 good fixes (seed 1: 2 of 1140).
        false_alarms = g["rejected_by_gate"]["total"] - 60
        check(0 <= false_alarms <= 5, "%s: %d good fixes rejected" % (f, false_alarms))
        check(g["accepted"]["total"] + g["rejected_by_gate"]["total"] == 1200, "%s: %s" % (f, g))
        check(with_gate[f]["updates"]["height_alone"]["attempted"]["total"] ==
              g["rejected_by_gate"]["total"], "%s: no height update for each rejected fix" % f)
        check(n["jumped"]["total"] == 60 and n["rejected_by_gate"]["total"] == 0,
              "%s without the gate: %s" % (f, n))
        a, b = read_timeseries(gated, f), read_timeseries(free, f)
        t = a["t_s"]
        span = range(t.index(680), t.index(1040))
        worst_gated = max(abs(a["err_dphi_m"][i]) for i in span)
        worst_free = max(abs(b["err_dphi_m"][i]) for i in span)
        worst_ratio = max(abs(a["err_dphi_m"][i]) / a["sigma_dphi_m"][i] for i in span)
        check(worst_gated < 30 and worst_ratio < 4,
              "%s with the gate: latitude error up to %.1f m (%.1f sigma)"
              % (f, worst_gated, worst_ratio))
        pulled = max(abs(b["err_dphi_m"][i]) / b["sigma_dphi_m"][i] for i in span)
        check(worst_free > 80 and pulled > 10,
              "%s without the gate: latitude error only %.1f m (%.1f sigma): the jump did not "
              "pull the estimate" % (f, worst_free, pulled))


def counts(app, tmp):
    """(c) The update counts of a 3-run Monte Carlo with an outage, a jump that overlaps another
    outage, the gate and the speed log: totals and per-run means add up, and the campaign split
    into 2 shards and merged writes the same summary."""
    common = ["--filter", "article,ekf", "--runs", "3", "--speed-log", "--gate", "0.999",
              "--gnss-outage", "200:30"]
    args = common + ["--gnss-outage", "700:10"] + JUMP
    single, dirs = campaign(app, tmp, "faults", args, 2, [1, 1])
    # A shard of another fault list is not of this campaign; the message shows every window.
    other = os.path.join(tmp, "faults-other")
    rc, _, err = run(app, common + JUMP + ["--shard", "1/2", "--out", other])
    check(rc == 0, "shard of other faults: exit %d %r" % (rc, err))
    rc, _, err = run(app, ["merge", dirs[0], other, "--out", os.path.join(tmp, "faults-bad")])
    expected = ("different options (--gnss-outage 200:30 --gnss-outage 700:10 against "
                "--gnss-outage 200:30)")
    check(rc == 2 and expected in err, "merge of other faults: exit %d %r" % (rc, err))
    with open(os.path.join(single, "summary.json")) as f:
        s = json.load(f)
    o = s["options"]
    check(o["gnss_outages"] == [{"start_s": 200, "duration_s": 30},
                                {"start_s": 700, "duration_s": 10}] and
          o["gnss_jumps"] == [{"start_s": 680, "duration_s": 60, "north_m": 500}] and
          o["gate_probability"] == 0.999, "summary.json options %s" % o)
    runs = 3
    for r in s["results"]:
        u, f = r["updates"], r["filter"]
        for kind in u.values():
            for c in kind.values():
                check(c["per_run"] == c["total"] / runs, "%s: per_run %s" % (f, c))
        g = {k: v["total"] for k, v in u["gnss"].items()}
        # 1200 epochs; 40 in outages (200-229, 700-709); the jump's 60 minus the 10 of 700-709.
        check(g["skipped_by_outage"] == 40 * runs and g["attempted"] == 1160 * runs,
              "%s: %s" % (f, g))
        check(g["jumped"] == 50 * runs and g["jumped_rejected_by_gate"] == 50 * runs,
              "%s: jumped %s" % (f, g))
        check(g["accepted"] + g["rejected_by_gate"] == g["attempted"], "%s: %s" % (f, g))
        check(g["rejected_by_gate"] - g["jumped_rejected_by_gate"] <= 5 * runs, "%s: %s" % (f, g))
        h = {k: v["total"] for k, v in u["height_alone"].items()}
        check(h["attempted"] == g["skipped_by_outage"] + g["rejected_by_gate"] and
              h["attempted"] == h["accepted"] + h["rejected_by_gate"], "%s: height %s" % (f, h))
        log = {k: v["total"] for k, v in u["speed_log"].items()}
        # The article filter folds the log into its GNSS or height update; kf's filters update
        # it on its own every epoch.
        expected_log = 0 if f == "article" else 1200 * runs
        check(log["attempted"] == expected_log and
              log["attempted"] == log["accepted"] + log["rejected_by_gate"],
              "%s: speed log %s" % (f, log))


def bad_fault_options(app, tmp):
    """(d) Bad fault or gate values: exit 2, one line, nothing written."""
    new = os.path.join(tmp, "bad", "deeper")
    cases = [
        (["--gnss-outage", "400"], "--gnss-outage 400: use START:DURATION"),
        (["--gnss-outage", "400:"], "--gnss-outage 400:: use START:DURATION"),
        (["--gnss-outage", "a:30"], "--gnss-outage a:30: use START:DURATION"),
        (["--gnss-outage", "400:30:5"], "--gnss-outage 400:30:5: use START:DURATION"),
        (["--gnss-outage", "400:nan"], "use START:DURATION"),
        (["--gnss-outage", "+400:30"], "use START:DURATION"),
        (["--gnss-outage", "-5:30"], "--gnss-outage -5:30: START must be 0 s or later"),
        (["--gnss-outage", "1200:30"], "START must be before the end of the run (1200 s)"),
        (["--gnss-outage", "400:0"], "--gnss-outage 400:0: DURATION must be positive"),
        (["--gnss-outage", "400:-30"], "DURATION must be positive"),
        (["--gnss-outage", "400:30", "500:30"], "500:30"),
        (["--gnss-jump", "600:60"], "--gnss-jump 600:60: use START:DURATION:METERS"),
        (["--gnss-jump", "600:60:500m"], "use START:DURATION:METERS"),
        (["--gnss-jump", "600:60:0"], "METERS must be non-zero and at most 100000 m"),
        (["--gnss-jump", "600:60:-100001"], "METERS must be non-zero"),
        (["--gnss-jump", "600:0:500"], "DURATION must be positive"),
        (["--gnss-jump", "1300:10:500"], "START must be before the end of the run"),
        (["--gate", "0"], "--gate 0: use a probability P with 0 < P < 1"),
        (["--gate", "1"], "--gate 1: use a probability"),
        (["--gate", "-0.5"], "--gate -0.5: use a probability"),
        (["--gate", "0.999x"], "--gate 0.999x: use a probability"),
        (["--gate", "nan"], "--gate nan: use a probability"),
        (["--gate", ""], "--gate : use a probability"),
        (["--gate", "0.9", "--gnss-outage", "10:x"], "--gnss-outage 10:x"),
        (["merge", "somewhere", "--gate", "0.9"], "--gate"),
        (["--gnss-outage", "10:5", "merge", "somewhere"],
         "--gnss-outage cannot be given with merge"),
    ]
    usage_errors(app, cases, new, os.path.dirname(new))
    rc, out, err = run(app, ["--help"])
    check(rc == 0 and all(o in out for o in ("--gnss-outage", "--gnss-jump", "--gate")),
          "--help lacks the fault options")


def faults(app):
    with tempfile.TemporaryDirectory() as tmp:
        bad_fault_options(app, tmp)
        outages(app, tmp)
        jump(app, tmp)
        counts(app, tmp)


def main():
    modes = {"errors": errors, "e2e": e2e, "shards": shards, "faults": faults}
    if len(sys.argv) != 3 or sys.argv[1] not in modes:
        print(__doc__, file=sys.stderr)
        return 2
    modes[sys.argv[1]](sys.argv[2])
    if failures:
        print("%d check(s) failed" % len(failures))
        return 1
    print("all checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
