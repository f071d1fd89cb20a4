#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""CTest checks of kf-gnss-ins (examples/gnss_ins/CMakeLists.txt runs them; DATA = data/gnss-imu).

    app_test.py errors APP DATA   bad options, malformed recordings, an unusable --out: exit 2,
                                  one line "kf-gnss-ins: ..." naming file and line, nothing created
    app_test.py e2e APP DATA      all filters, --smooth, a 60 s slice of the drive, a 10 s outage:
                                  summary.json, the filters agree, the .pos files parse, --force

Each check prints what it checked; the first failure exits 1.
"""

import datetime
import json
import os
import shutil
import subprocess
import sys
import tempfile

FILTERS = ["ekf", "ukf", "sr-ekf", "sr-ukf"]
OUTAGE_KEYS = ["start_s", "end_s", "end_horizontal_m", "end_vertical_m", "max_horizontal_m",
               "max_vertical_m", "sigma3_horizontal_end_m"]
SCORE_KEYS = ["outages", "median_end_horizontal_m", "max_end_horizontal_m",
              "rms_horizontal_outside_m", "rms_vertical_outside_m"]
POS_FIELDS = 18  # report.hpp's write_pos: date time lat lon height Q ns, 6 sigmas, age ratio, v


def check(ok, what):
    if not ok:
        print("FAIL:", what)
        sys.exit(1)
    print("ok:", what)


def run(app, args):
    p = subprocess.run([app] + args, capture_output=True, text=True, timeout=600)
    return p.returncode, p.stdout, p.stderr


def read(path, mode="r"):
    with open(path, mode) as f:
        return f.read()


def write(path, text):
    with open(path, "w") as f:
        f.write(text)


def epoch_time(line):
    """POSIX seconds of a .pos line's date and time read as UTC (the IMU file's scale)."""
    date, time = line.split()[:2]
    t = datetime.datetime.strptime(date + " " + time, "%Y/%m/%d %H:%M:%S.%f")
    return t.replace(tzinfo=datetime.timezone.utc).timestamp()


def make_slice(data, dst, start_s, end_s):
    """The drive's GNSS epochs at [start_s, end_s] s after its first one (with the header) and its
    IMU rows within 3 s of them, as dst/gnss_slice.pos and dst/imu_slice.csv."""
    src = os.path.join(data, "drive_0708")
    lines = read(os.path.join(src, "gnss_1934_sf.pos")).splitlines()
    header, rows = [l for l in lines if l.startswith("%")], [l for l in lines if l[:1].isdigit()]
    t0 = epoch_time(rows[0])
    kept = [l for l in rows if start_s - 1e-6 <= epoch_time(l) - t0 <= end_s + 1e-6]
    first, last = epoch_time(kept[0]), epoch_time(kept[-1])
    os.makedirs(dst)
    write(os.path.join(dst, "gnss_slice.pos"), "\n".join(header + kept) + "\n")
    with open(os.path.join(src, "imu_1934_sf.csv")) as f, \
            open(os.path.join(dst, "imu_slice.csv"), "w") as out:
        out.writelines(l for l in f if first - 3 <= float(l.split(",", 1)[0]) <= last + 3)
    return kept


def no_staging(folder):
    left = [n for n in os.listdir(folder) if n.startswith(".")]
    check(left == [], "no staging folder left beside the output (%s)" % (left or "none"))


def refused(app, args, out, expected, what, top=None):
    """Exit code 2, one stderr line "kf-gnss-ins: ..." holding every `expected`, and `top` (out's
    parent unless given) not created."""
    rc, _, err = run(app, args + ["--out", out])
    lines = err.strip().splitlines()
    check(rc == 2, "%s: exit code %d (expected 2)" % (what, rc))
    check(len(lines) == 1 and lines[0].startswith("kf-gnss-ins:"),
          "%s: one stderr line starting with 'kf-gnss-ins:' (got %r)" % (what, err))
    for e in expected:
        check(e in err, "%s: the message names %r" % (what, e))
    top = top or os.path.dirname(out)
    check(not os.path.exists(top), "%s: %s not created" % (what, top))


def errors(app, data):
    with tempfile.TemporaryDirectory() as tmp:
        good = os.path.join(tmp, "slice")
        make_slice(data, good, 100, 120)
        out = os.path.join(tmp, "new", "out")
        slice_args = ["--data", good]
        cases = [
            (slice_args + ["--filter", "kalman"], ["--filter kalman", "choose ekf"]),
            (["--data", "/nonexistent"], ["/nonexistent: not a directory"]),
            (slice_args + ["--outages", "10"], ['--outages: "10" is not START:LENGTH']),
            (slice_args + ["--outages", "10:-5"], ['--outages: "10:-5" needs START']),
            (slice_args + ["--outages", "30:5,20:5"], ['"20:5" overlaps or precedes']),
            (slice_args + ["--setup", "boat"], ["--setup boat: choose drive or walk"]),
        ]
        for args, expected in cases:
            refused(app, args, out, expected, " ".join(args[2 if args[1] == good else 0:]))

        # Malformed recordings, each a copy of the slice with one file edited (or removed).
        def damaged(name, fname, edit):
            d = os.path.join(tmp, name)
            shutil.copytree(good, d)
            p = os.path.join(d, fname)
            if edit is None:
                os.remove(p)
            else:
                write(p, "\n".join(edit(read(p).splitlines())) + "\n")
            return d

        def line(i, change):  # 1-based line i changed
            return lambda lines: lines[:i - 1] + [change(lines[i - 1])] + lines[i:]

        imu, pos = "imu_slice.csv", "gnss_slice.pos"
        no_height = line(11, lambda l: " ".join(l.split()[:4] + ["nan"] + l.split()[5:]))
        bad = [  # (the .pos file's line 11 is its data line 10: line 1 is the header)
            (damaged("truncated", imu, line(50, lambda l: ",".join(l.split(",")[:-3]))),
             [imu + ":50: 8 fields, expected 11"], "IMU line 50 without its last 3 fields"),
            (damaged("wide", imu, line(60, lambda l: l + ",0.0")),
             [imu + ":60: 12 fields, expected 11"], "IMU line 60 with 12 columns"),
            (damaged("swapped", imu, lambda L: L[:99] + [L[100], L[99]] + L[101:]),
             [imu + ":101: time ", "is not after the previous line's"],
             "IMU lines 100 and 101 swapped"),
            (damaged("nan", pos, no_height), [pos + ":11: field 5 (height) is not finite"],
             "a nan height in the .pos"),
            (damaged("nopos", pos, None), ["nopos: expected exactly one gnss_*.pos, found none"],
             "no .pos file"),
        ]
        for folder, expected, what in bad:
            refused(app, ["--data", folder], out, expected, what)

        plain = os.path.join(tmp, "file")
        write(plain, "not a folder\n")
        sub = os.path.join(plain, "sub")
        refused(app, slice_args, sub, ["cannot create"], "--out under a regular file", sub)
        check(read(plain) == "not a folder\n", "--out under a regular file: the file unchanged")
        no_staging(tmp)

        # Last, as CLI11's own message: still one line naming the app.
        refused(app, slice_args + ["--noise-factor", "-1"], out, ["--noise-factor"],
                "--noise-factor -1")


def check_scores(s, what):
    missing = [k for k in SCORE_KEYS if k not in s]
    check(not missing, "%s has the score keys (missing %s)" % (what, missing or "none"))
    check(len(s["outages"]) == 1 and all(k in s["outages"][0] for k in OUTAGE_KEYS),
          "%s: one outage with %s" % (what, ", ".join(OUTAGE_KEYS)))
    o = s["outages"][0]
    check(abs(o["start_s"] - 20) < 1e-9 and abs(o["end_s"] - 30) < 1e-9,
          "%s: the outage is 20-30 s (%s-%s)" % (what, o["start_s"], o["end_s"]))
    check(s["rms_horizontal_outside_m"] < 0.05,
          "%s: RMS horizontal error outside the outage %.4f m < 0.05 m"
          % (what, s["rms_horizontal_outside_m"]))


def check_pos(path, epochs, t_first):
    """A solution .pos: '%' header lines, then rows of POS_FIELDS fields at epochs of the input (in
    order), Q = 2 exactly inside the outage (20-30 s after the slice's first epoch), else 1, and
    lat/lon within 0.01 deg of the input's."""
    name = os.path.basename(path)
    lines = read(path).splitlines()
    header = next((i for i, l in enumerate(lines) if not l.startswith("%")), len(lines))
    rows = [l.split() for l in lines[header:]]
    check(header > 0 and all(len(r) == POS_FIELDS for r in rows),
          "%s: %d '%%' header lines, then rows of %d fields" % (name, header, POS_FIELDS))
    check(len(rows) >= 230, "%s: %d rows of %d epochs (>= 230)" % (name, len(rows), len(epochs)))
    by_time = {tuple(e[:2]): e for e in epochs}
    keys = [tuple(r[:2]) for r in rows]
    check(all(k in by_time for k in keys) and keys == sorted(set(keys)),
          "%s: each row at an epoch of the input, in order, once" % name)
    t_s = [round(epoch_time(" ".join(r[:2])) - t_first, 3) for r in rows]
    wrong_q = [(t, r[5]) for t, r in zip(t_s, rows) if r[5] != ("2" if 20 <= t <= 30 else "1")]
    check(not wrong_q, "%s: Q = 2 exactly at the 20-30 s outage epochs, 1 elsewhere (wrong: %s)"
          % (name, wrong_q[:5] or "none"))
    far = [t for t, r in zip(t_s, rows)
           if max(abs(float(r[i]) - float(by_time[tuple(r[:2])][i])) for i in (2, 3)) > 0.01]
    check(not far, "%s: lat/lon within 0.01 deg of the input's (off at %s)"
          % (name, far[:5] or "none"))
    return len(rows)


def e2e(app, data):
    with tempfile.TemporaryDirectory() as tmp:
        sl = os.path.join(tmp, "slice")
        kept = make_slice(data, sl, 100, 160)
        epochs = [l.split() for l in kept]
        t_first = epoch_time(kept[0])
        check(len(epochs) == 241, "the slice has %d GNSS epochs (241: 60 s at 4 Hz)" % len(epochs))
        out = os.path.join(tmp, "out")
        args = ["--data", sl, "--setup", "drive", "--filter", "all", "--outages", "20:10",
                "--smooth", "--out", out]
        rc, stdout, err = run(app, args)
        check(rc == 0, "run: exit code %d (stderr %r)" % (rc, err[-500:]))
        no_staging(tmp)
        summary_bytes = read(os.path.join(out, "summary.json"), "rb")
        nonfinite = []  # nlohmann writes NaN and infinities as null; Python's NaN, Infinity
        s = json.loads(summary_bytes, parse_constant=nonfinite.append)
        check(s.get("app") == "kf-gnss-ins", "summary.json app = %r" % s.get("app"))
        res = {r.get("filter"): r for r in s.get("results", [])}
        check(len(s["results"]) == 4 and sorted(res) == sorted(FILTERS),
              "summary.json has one result per filter %s" % sorted(res))
        check(not nonfinite and b"null" not in summary_bytes,
              "every number of summary.json is finite (no null, NaN or Infinity)")
        for f in FILTERS:
            r = res[f]
            check_scores(r, f)
            check_scores(r.get("smoothed", {}), f + " smoothed")
            check(isinstance(r.get("rejected_updates"), dict) and "total" in r["rejected_updates"]
                  and "wall_time_s" in r, "%s: rejected_updates.total and wall_time_s" % f)
            causal, smoothed = r["outages"][0], r["smoothed"]["outages"][0]
            check(smoothed["max_horizontal_m"] < causal["max_horizontal_m"],
                  "%s: largest horizontal error in the outage smoothed %.3f m < causal %.3f m"
                  % (f, smoothed["max_horizontal_m"], causal["max_horizontal_m"]))

        # The four filters agree at the outage's end. They start fresh 100 s into the drive and
        # coast 10 s, so the error is about a metre (measured: 0.86-0.87 m); 10 % of it is less
        # than 0.1 m, and below 1 m the tolerance is 0.1 m.
        ends = {f: res[f]["outages"][0]["end_horizontal_m"] for f in FILTERS}
        largest, spread = max(ends.values()), max(ends.values()) - min(ends.values())
        tol, kind = (0.1, "0.1 m absolute, all below 1 m") if largest < 1 else \
            (0.1 * largest, "10 % relative")
        check(spread <= tol, "outage end errors %s m agree: spread %.3f m <= %.3f m (%s)"
              % (", ".join("%s %.3f" % kv for kv in ends.items()), spread, tol, kind))

        files = sorted(os.listdir(out))
        expected = sorted(["summary.json"] + [n % (f, s) for f in FILTERS for s in (
            "", "_smoothed") for n in ("track_%s%s.csv", "solution_%s%s.pos")])
        check(files == expected, "the output files %s" % files)
        for f in FILTERS:
            for suffix in ("", "_smoothed"):
                n = check_pos(os.path.join(out, "solution_%s%s.pos" % (f, suffix)), epochs, t_first)
                rows = read(os.path.join(out, "track_%s%s.csv" % (f, suffix))).splitlines()
                check(rows[0].startswith("t_s,") and len(rows) == n + 1 and
                      len({r.count(",") for r in rows}) == 1,
                      "track_%s%s.csv: a header and one row per .pos row" % (f, suffix))

        rc, _, err = run(app, args)
        check(rc == 2 and "--force" in err, "again without --force: exit %d, %r mentions --force"
              % (rc, err.strip()))
        same = read(os.path.join(out, "summary.json"), "rb") == summary_bytes
        check(sorted(os.listdir(out)) == files and same,
              "again without --force: the folder unchanged (files and summary.json bytes)")
        no_staging(tmp)
        write(os.path.join(out, "stale.txt"), "from before\n")
        rc, _, err = run(app, args + ["--force"])
        check(rc == 0, "--force: exit code %d (stderr %r)" % (rc, err[-500:]))
        check(sorted(os.listdir(out)) == files, "--force: the folder replaced (stale.txt gone)")
        check(json.loads(read(os.path.join(out, "summary.json"))).get("app") == "kf-gnss-ins",
              "--force: a new summary.json")
        no_staging(tmp)


def main():
    modes = {"errors": errors, "e2e": e2e}
    if len(sys.argv) != 4 or sys.argv[1] not in modes:
        print(__doc__, file=sys.stderr)
        return 2
    modes[sys.argv[1]](sys.argv[2], sys.argv[3])
    print("all checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
