#!/usr/bin/python3
"""Replay regression (tests/regress/README.md): reruns the estimator on a
recorded log and compares its outputs with the stored references.

  compare.py --name NAME --log LOG[.gz] --replay QMB_REPLAY --dump REGRESS_DUMP
             --work DIR --ref REFDIR [--every N] [--tol-scale K] [--update]
             [--regen TEXT]
  compare.py --name NAME --log DUMP --step "CMD" --start-pose-file FILE ... (the same)

Steps: LOG (gzip-compressed if it ends in .gz) is decompressed into DIR;
qmb-replay --no-plots runs the estimator node on it (LCM input path);
qmb-regress-dump writes every filter's estimates (NAME_<filter>.csv, every
N-th step; NAME_<filter>_steps.csv, every step); report.json (the figures
against the ground truth) is flattened into NAME_figures.csv. With --step,
CMD (qmb-regress-step, maybe under an emulator) runs on the sensor dump DUMP
instead and writes NAME_qmb.csv and NAME_qmb_steps.csv. With --update
these files replace REFDIR/NAME_*; otherwise each is compared with its
reference field by field with the tolerances of TOLERANCES (times K), and
every field out of tolerance is reported with the step, the old and the new
value. Exit status: 0 equal within tolerance (or updated), 1 a difference or
a failed run, 2 a bad command line.
"""
import argparse
import csv
import gzip
import json
import math
import os
import re
import shlex
import shutil
import subprocess
import sys
import time

# (column pattern, absolute tolerance, relative tolerance, unit); the first
# matching pattern applies; |new - old| <= abs + rel * |old|, times
# --tol-scale. abs = rel = 0: the field must be identical (as written).
TOLERANCES = [
    (r"^(seq|utime|has_cov|contact_\d+|status|faults|iter)$", 0, 0, "exact"),
    (r"\.pos_[xyz]$|^com_[xyz]$", 1e-6, 0, "m"),
    (r"\.quat_[wxyz]$", 1e-6, 0, "(unit quaternion)"),
    (r"\.vel_[xyz]$|^com_vel_[xyz]$", 1e-6, 0, "m/s"),
    (r"\.angvel_[xyz]$", 1e-6, 0, "rad/s"),
    (r"\.var_", 1e-15, 1e-6, "(variance, relative)"),
    (r"^res_", 1e-9, 1e-6, "m or m/s (relative)"),
    (r"^(gyro|acc)_bias_", 1e-6, 0, "rad/s or m/s^2"),
]
# the figures of report.json: integers, booleans, strings and nulls identical,
# other numbers |new - old| <= 1e-6 + 1e-6 |old|
FIG_ABS, FIG_REL = 1e-6, 1e-6
# figures left out: wall-clock times of the steps
FIG_SKIP = re.compile(r"step_ns")
MAX_REPORTED = 25


def tolerance(col):
    for pat, a, r, unit in TOLERANCES:
        if re.search(pat, col):
            return a, r, unit
    return None


def only_in(a, b):
    """the items of a that are not in b, in a's order"""
    return [x for x in a if x not in b]


def flatten(obj, prefix, out):
    if isinstance(obj, dict):
        for k, v in obj.items():
            flatten(v, f"{prefix}.{k}" if prefix else k, out)
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            flatten(v, f"{prefix}[{i}]", out)
    elif not FIG_SKIP.search(prefix):
        if obj is None:
            s = "null"
        elif isinstance(obj, bool):
            s = "true" if obj else "false"
        elif isinstance(obj, int):
            s = "int:%d" % obj
        elif isinstance(obj, float):
            s = repr(obj)
        else:
            s = "str:" + str(obj).replace("\n", " ")
        out.append((prefix, s))


def write_figures(report, path):
    with open(report) as f:
        rep = json.load(f)
    rows = []
    flatten(rep, "", rows)
    with open(path, "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(["key", "value"])
        w.writerows(rows)


def read_csv(path):
    with open(path) as f:
        lines = f.read().splitlines()
    if not lines:
        raise ValueError(f"{path} is empty")
    head = lines[0].split(",")
    rows = [ln.split(",") for ln in lines[1:]]
    for i, r in enumerate(rows):
        if len(r) != len(head):
            raise ValueError(f"{path}:{i + 2}: {len(r)} fields, header has {len(head)}")
    return head, rows


def num(s):
    try:
        return float(s)
    except ValueError:
        return None


def differs(old, new, a, r, scale):
    """None if equal within tolerance, else |new - old| (inf if not comparable)."""
    if old == new:
        return None
    if a == 0 and r == 0:
        return math.inf
    x, y = num(old), num(new)
    if x is None or y is None:
        return math.inf
    if math.isnan(x) or math.isnan(y):
        return None if math.isnan(x) and math.isnan(y) else math.inf
    d = abs(y - x)
    return None if d <= scale * (a + r * abs(x)) else d


def compare_table(ref, new, scale, problems, stats):
    """Estimate tables: rows by seq, columns by name."""
    name = os.path.basename(ref)
    rh, rr = read_csv(ref)
    nh, nr = read_csv(new)
    if rh != nh:
        problems.append(f"{name}: columns differ (missing: {only_in(rh, nh) or '-'};"
                        f" new: {only_in(nh, rh) or '-'})")
        return
    tols = []
    for c in rh:
        t = tolerance(c)
        if t is None:
            problems.append(f"{name}: column {c} has no stated tolerance (compare.py TOLERANCES)")
            return
        tols.append(t)
    if len(rr) != len(nr):
        problems.append(f"{name}: {len(rr)} rows in the reference, {len(nr)} now")
    iseq = rh.index("seq")
    fields = {}
    for ro, rn in zip(rr, nr):
        if ro[iseq] != rn[iseq]:
            problems.append(f"{name}: row of seq {ro[iseq]} in the reference is seq {rn[iseq]} now")
            break
        for j, (a, r, unit) in enumerate(tols):
            d = differs(ro[j], rn[j], a, r, scale)
            if d is None:
                x, y = num(ro[j]), num(rn[j])
                if x is not None and y is not None and not math.isnan(x):
                    key = unit
                    stats[key] = max(stats.get(key, 0.0), abs(y - x))
                continue
            f = fields.setdefault(rh[j], [0, ro[iseq], ro[j], rn[j], d, a, r, unit])
            f[0] += 1
    for col, (n, seq, old, new_, d, a, r, unit) in fields.items():
        if a == 0 and r == 0:
            how = "must be identical"
        else:
            how = f"|diff| {d:.3g}, tolerance {scale * a:g} + {scale * r:g}*|old| {unit}"
        problems.append(
            f"{name}: field {col}: {n} of {len(rr)} rows out of tolerance, first at step (seq) "
            f"{seq}: old {old}, new {new_} ({how})")


def compare_figures(ref, new, scale, problems):
    name = os.path.basename(ref)
    with open(ref, newline="") as f:
        old = dict(list(csv.reader(f))[1:])
    with open(new, newline="") as f:
        cur = dict(list(csv.reader(f))[1:])
    problems += [f"{name}: figure {k} missing now" for k in only_in(old, cur)]
    problems += [f"{name}: figure {k} new (not in the reference)" for k in only_in(cur, old)]
    for k, v in old.items():
        if k not in cur or cur[k] == v:
            continue
        exact = not (re.match(r"^[-+0-9.eE]+$", v) and re.match(r"^[-+0-9.eE]+$", cur[k]))
        d = differs(v, cur[k], 0 if exact else FIG_ABS, 0 if exact else FIG_REL, scale)
        if d is not None:
            problems.append(f"{name}: figure {k}: old {v}, new {cur[k]}"
                            f" (tolerance {'identical' if exact else f'{scale * FIG_ABS:g} + {scale * FIG_REL:g}*|old|'})")


def compare_dirs(ref, new, name, scale):
    """Compares new/NAME_*.csv with ref/NAME_*.csv. Returns the problems, the
    largest difference within tolerance per unit, the number of references."""
    made = sorted(f for f in os.listdir(new) if f.startswith(name + "_"))
    problems, stats = [], {}
    if not os.path.isdir(ref):
        return [f"no reference folder {ref}"], stats, 0
    refs = sorted(f for f in os.listdir(ref) if f.startswith(name + "_") and f.endswith(".csv"))
    if not refs:
        problems.append(f"no reference files {name}_*.csv in {ref}")
    problems += [f"{f}: in the reference, not written now" for f in only_in(refs, made)]
    problems += [f"{f}: written now, not in the reference" for f in only_in(made, refs)]
    # the estimates first, the figures (derived from them) last
    for f in sorted(refs, key=lambda f: (f.endswith("_figures.csv"), f)):
        if f not in made:
            continue
        r, n = os.path.join(ref, f), os.path.join(new, f)
        try:
            if f.endswith("_figures.csv"):
                compare_figures(r, n, scale, problems)
            else:
                compare_table(r, n, scale, problems, stats)
        except ValueError as e:
            problems.append(str(e))
    return problems, stats, len(refs)


def run(cmd, log):
    with open(log, "w") as f:
        p = subprocess.run(cmd, stdout=f, stderr=subprocess.STDOUT)
    if p.returncode != 0:
        with open(log) as f:
            sys.stderr.write(f.read()[-4000:])
        raise SystemExit(f"compare.py: {' '.join(cmd)} exited {p.returncode} (output in {log})")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--name", required=True)
    ap.add_argument("--log", required=True)
    ap.add_argument("--replay", help="qmb-replay")
    ap.add_argument("--dump", help="qmb-regress-dump")
    ap.add_argument("--step", help="instead of --replay/--dump: the qmb-regress-step command "
                    "(LOG is then a sensor dump)")
    ap.add_argument("--start-pose-file", help="with --step: the file holding X,Y,Z,QW,QX,QY,QZ")
    ap.add_argument("--work", required=True)
    ap.add_argument("--ref", required=True)
    ap.add_argument("--every", type=int, default=10)
    ap.add_argument("--tol-scale", type=float, default=1.0)
    ap.add_argument("--update", action="store_true")
    ap.add_argument("--regen", default="cmake --build BUILD --target regress_update")
    o = ap.parse_args()
    if not re.match(r"^[a-z0-9_]+$", o.name):
        ap.error("--name: lower-case letters, digits and _ only")
    if not (o.step and o.start_pose_file) and not (o.replay and o.dump):
        ap.error("give --replay and --dump, or --step and --start-pose-file")
    if o.every < 1 or not (math.isfinite(o.tol_scale) and o.tol_scale > 0):
        ap.error("--every must be >= 1, --tol-scale finite and > 0")
    t0 = time.monotonic()
    work = os.path.abspath(o.work)
    shutil.rmtree(work, ignore_errors=True)
    new = os.path.join(work, "new")
    os.makedirs(new)
    log = os.path.join(work, o.name + ".lcmlog")
    opener = gzip.open if o.log.endswith(".gz") else open
    with opener(o.log, "rb") as fi, open(log, "wb") as fo:
        shutil.copyfileobj(fi, fo)
    if o.step:
        with open(o.start_pose_file) as f:
            pose = f.read().strip()
        run(shlex.split(o.step) + ["--every", str(o.every), "--start-pose", pose, log, new, o.name],
            os.path.join(work, "step.out"))
    else:
        out = os.path.join(work, "out")
        run([o.replay, "--no-plots", "--out", out, log], os.path.join(work, "replay.out"))
        run([o.dump, "--every", str(o.every), os.path.join(out, "run.lcmlog"), new, o.name],
            os.path.join(work, "dump.out"))
        write_figures(os.path.join(out, "report.json"), os.path.join(new, o.name + "_figures.csv"))
    made = sorted(f for f in os.listdir(new) if f.startswith(o.name + "_"))

    if o.update:
        os.makedirs(o.ref, exist_ok=True)
        for f in os.listdir(o.ref):
            if f.startswith(o.name + "_") and f.endswith(".csv"):
                os.remove(os.path.join(o.ref, f))
        for f in made:
            shutil.copy(os.path.join(new, f), os.path.join(o.ref, f))
        print(f"compare.py: {o.name}: wrote {len(made)} reference files to {o.ref}: {' '.join(made)}")
        return 0

    problems, stats, nref = compare_dirs(o.ref, new, o.name, o.tol_scale)
    secs = time.monotonic() - t0
    if problems:
        print(f"compare.py: {o.name}: the estimates moved ({len(problems)} problems):")
        for p in problems[:MAX_REPORTED]:
            print("  " + p)
        if len(problems) > MAX_REPORTED:
            print(f"  ... and {len(problems) - MAX_REPORTED} more")
        print(f"  new outputs in {new}; reference in {os.path.abspath(o.ref)}")
        print(f"  if the change is intended, regenerate the references with: {o.regen}")
        print("  and review and commit tests/regress/ref (git diff --stat tests/regress/ref)")
        return 1
    big = ", ".join(f"{u} {v:.3g}" for u, v in sorted(stats.items()))
    print(f"compare.py: {o.name}: {nref} files equal to the reference within tolerance"
          f" (largest absolute differences by tolerance class: {big or 'none'}); {secs:.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
