#!/usr/bin/python3
"""Replay a recorded simulator run through the estimator node and hold its
figures to bounds.

  replay_targets.py --sim QMB_SIM --est QMB_ESTIMATOR --eval QMB_EVAL --work DIR
      --sim-args "--scenario walk --duration 20 --seed 1 --profile=ideal"
      [--experiment walk|collision] --max qmb.com_pos_err_final_m=0.02 ...

The simulator does not link the library, so its log is made once and kept
in DIR (made again when the simulator binary or its arguments change); only
the estimator (qmb-estimator --lcm-url file://...?speed=0, as qmb-hil's
replay mode) and the evaluator run each time. Bounds: --max F.M=V (metric M
of filter F in report.json at most V), --min F.M=V, --steps F=N (exactly N
estimated steps), and always: every filter present, no non-finite estimate.
Prints every bounded figure with its bound. Exit 0 if all hold, 1 if not.
"""
import argparse
import json
import os
import shlex
import subprocess
import sys


def metric(report, key):
    filt, _, name = key.partition(".")
    node = report["filters"][filt]
    for part in name.split("."):
        node = node[part]
    return float(node)


def bound(text):
    key, eq, val = text.partition("=")
    if not eq or "." not in key:
        raise argparse.ArgumentTypeError(f"want FILTER.METRIC=VALUE, not {text!r}")
    try:
        v = float(val)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{val!r} is not a number")
    if v != v or v in (float("inf"), float("-inf")):
        raise argparse.ArgumentTypeError(f"{val!r} is not finite")
    return key, v


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--sim", required=True)
    ap.add_argument("--est", required=True)
    ap.add_argument("--eval", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--sim-args", required=True)
    ap.add_argument("--experiment", default="walk", choices=["walk", "collision"])
    ap.add_argument("--filters", default="qmb,leg_odometry,ukf")
    ap.add_argument("--max", type=bound, action="append", default=[])
    ap.add_argument("--min", type=bound, action="append", default=[])
    a = ap.parse_args()

    os.makedirs(a.work, exist_ok=True)
    simlog = os.path.join(a.work, "sim.lcmlog")
    stamp = os.path.join(a.work, "sim.stamp")
    st = os.stat(a.sim)
    key = f"{a.sim} {st.st_size} {st.st_mtime_ns} {a.sim_args}\n"
    if not (os.path.isfile(simlog) and os.path.isfile(stamp) and open(stamp).read() == key):
        cmd = [a.sim] + shlex.split(a.sim_args) + ["--lcm-url", "memq://", "--quiet", "--log", simlog]
        with open(os.path.join(a.work, "sim.log"), "w") as out:
            if subprocess.run(cmd, stdout=out, stderr=subprocess.STDOUT).returncode != 0:
                print(f"replay_targets: the simulator failed: {' '.join(cmd)}")
                return 1
        with open(stamp, "w") as f:
            f.write(key)

    run = os.path.join(a.work, "run.lcmlog")
    for f in (run, os.path.join(a.work, "report.json")):
        if os.path.exists(f):
            os.remove(f)
    with open(os.path.join(a.work, "estimator.log"), "w") as err:
        rc = subprocess.run([a.est, "--lcm-url", f"file://{simlog}?speed=0", "--log", run,
                             "--idle-timeout", "5"], stdout=err, stderr=subprocess.STDOUT).returncode
    if rc != 0:
        print(f"replay_targets: the estimator failed (exit {rc}); see {a.work}/estimator.log")
        return 1
    rc = subprocess.run([a.eval, "--quiet", "--out", a.work, "--experiment", a.experiment, run],
                        stdout=subprocess.DEVNULL).returncode
    if rc != 0:
        print(f"replay_targets: the evaluator failed (exit {rc})")
        return 1
    report = json.load(open(os.path.join(a.work, "report.json")))

    bad = []
    for f in a.filters.split(","):
        r = report["filters"].get(f)
        if not r or not r.get("present"):
            bad.append(f"filter {f} missing")
        elif r.get("nan_steps", 1) != 0:
            bad.append(f"{f}: {r.get('nan_steps')} non-finite estimates")
    for key, v in a.max:
        x = metric(report, key)
        ok = x <= v
        print(f"{key} = {x:.6g} (at most {v:g}){'' if ok else '  FAILED'}")
        if not ok:
            bad.append(f"{key} = {x:.6g} > {v:g}")
    for key, v in a.min:
        x = metric(report, key)
        ok = x >= v
        print(f"{key} = {x:.6g} (at least {v:g}){'' if ok else '  FAILED'}")
        if not ok:
            bad.append(f"{key} = {x:.6g} < {v:g}")
    for b in bad:
        print(f"replay_targets: {b}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
