#!/usr/bin/python3
"""Checks the output folder of a qmb-hil scenario suite.

    check_suite.py DIR --scenarios A,B,.. [--seeds N] [--filters qmb,leg_odometry,ukf]
                   [--ahead METRIC]... [--max-mean SCENARIO:FILTER.METRIC=V]...
                   [--min-mean SCENARIO:FILTER.METRIC=V]...
                   [--max-gyro-ratio FILTER=V]...

  - summary.md, summary.json and summary.png written;
  - every scenario of --scenarios ran with N seeds, every run exited 0 and
    left a report.json (and no other scenario ran);
  - every run's report.json has the documented keys for all three filters
    (NEES and the gyro reference included), and every filter of --filters is
    present, never non-finite and answered every truth sample;
  - summary.json carries, per scenario and present filter, mean / min / max /
    std of the key metrics (the NEES only for a filter with a covariance);
  - --ahead METRIC: in every scenario QMB-UKF's mean over the seeds is below
    leg odometry's; --max-mean / --min-mean: a scenario's mean at most / at
    least V (the README's figures with their margins, a target's bounds);
    --max-gyro-ratio: in every run, FILTER's
    angular velocity error on each gyro axis at most V times the raw gyro's.
"""
import argparse
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import hil_report  # noqa: E402

SUMMARY_METRICS = ("com_pos_err_final_m", "com_pos_err_rms_m", "yaw_err_final_rad",
                   "tilt_err_rms_rad", "com_vel_err_rms_mps", "ang_vel_err_rms_radps",
                   "nees.position.mean", "steps", "nan_steps")


def mean_problems(summ, ahead, max_mean, min_mean=()):
    """--ahead, --max-mean and --min-mean on the summary's means over the seeds"""
    fails = []
    means = {s["name"]: s["filters"] for s in summ["scenarios"]}

    def mean(scen, filt, key):
        st = means.get(scen, {}).get(filt, {}).get(key)
        return st["mean"] if st else None

    for key in ahead:
        for scen in means:
            q, lo = mean(scen, "qmb", key), mean(scen, "leg_odometry", key)
            ok = q is not None and lo is not None and q < lo
            print("  %-18s %s: QMB-UKF %.4g, leg odometry %.4g%s" % (
                scen, key, q if q is not None else float("nan"),
                lo if lo is not None else float("nan"), "" if ok else "  <- not ahead"))
            if not ok:
                fails.append("%s %s: QMB-UKF %r not below leg odometry %r" % (scen, key, q, lo))
    for spec, top in [(x, True) for x in max_mean] + [(x, False) for x in min_mean]:
        opt = "--max-mean" if top else "--min-mean"
        try:
            scen, rest = spec.split(":", 1)
            name, lim = rest.split("=", 1)
            filt, key = name.split(".", 1)
            float(lim)
        except ValueError:
            fails.append("%s %r: not SCENARIO:FILTER.METRIC=V" % (opt, spec))
            continue
        v = mean(scen, filt, key)
        if v is None or not (v <= float(lim) if top else v >= float(lim)):
            fails.append("%s %s.%s: mean %r, %s %s" % (scen, filt, key, v, opt, lim))
    return fails


def gyro_problems(d, summ, specs):
    """--max-gyro-ratio FILTER=V on every run's report"""
    fails, worst = [], {}
    for spec in specs:
        try:
            filt, lim = spec.split("=", 1)
            lim = float(lim)
        except ValueError:
            fails.append("--max-gyro-ratio %r: not FILTER=V" % spec)
            continue
        for s in summ["scenarios"]:
            for r in s["runs"]:
                if not r["ok"]:
                    continue
                rep = json.load(open(os.path.join(d, r["dir"], "report.json")))
                ref = rep["sensor_reference"]["gyro_vs_filters"].get(filt) or {}
                ratios = ref.get("ratio_to_gyro") or {}
                for ax in rep["sensor_reference"]["gyro_axes"]:
                    v = ratios.get(ax)
                    worst[filt] = max(worst.get(filt, 0), v if isinstance(v, float) else 0)
                    if not (isinstance(v, float) and v <= lim):
                        fails.append("%s seed %d: %s gyro ratio %s %r, limit %g" %
                                     (s["name"], r["seed"], filt, ax, v, lim))
        print("  gyro ratio, %s: worst %.3f of the runs (limit %g)" % (filt, worst.get(filt, 0), lim))
    return fails


def main(argv):
    ap = argparse.ArgumentParser()
    ap.add_argument("dir")
    ap.add_argument("--scenarios", required=True)
    ap.add_argument("--seeds", type=int, default=1)
    ap.add_argument("--filters", default=",".join(hil_report.FILTERS))
    ap.add_argument("--ahead", action="append", default=[])
    ap.add_argument("--max-mean", action="append", default=[])
    ap.add_argument("--min-mean", action="append", default=[])
    ap.add_argument("--max-gyro-ratio", action="append", default=[])
    a = ap.parse_args(argv[1:])
    want = [s for s in a.scenarios.split(",") if s]
    filters = [f for f in a.filters.split(",") if f]
    fails = []
    for f in ("summary.md", "summary.json", "summary.png"):
        p = os.path.join(a.dir, f)
        if not (os.path.exists(p) and os.path.getsize(p) > 100):
            fails.append("%s not written" % f)
    if fails:
        print("FAIL:\n  " + "\n  ".join(fails))
        return 1
    summ = json.load(open(os.path.join(a.dir, "summary.json")))
    got = [s["name"] for s in summ["scenarios"]]
    if sorted(got) != sorted(want):
        fails.append("scenarios that ran: %s, want %s" % (got, want))
    for s in summ["scenarios"]:
        has_cov = {f: True for f in filters}  # NEES only where every run had a covariance
        if len(s["runs"]) != a.seeds:
            fails.append("%s: %d runs, want %d seeds" % (s["name"], len(s["runs"]), a.seeds))
        for r in s["runs"]:
            where = "%s seed %d" % (s["name"], r["seed"])
            if not r["ok"]:
                fails.append("%s: the run failed (exit %d, see %s/run.out)" %
                             (where, r["exit"], r["dir"]))
                continue
            rep = json.load(open(os.path.join(a.dir, r["dir"], "report.json")))
            fails += ["%s: %s" % (where, x) for x in hil_report.key_problems(rep)]
            fails += ["%s: %s" % (where, x) for x in hil_report.coverage_problems(rep, filters)]
            for f in filters:
                has_cov[f] &= bool(rep["filters"][f]["nees"]["has_cov"])
            print("  %-18s seed %d: %5.1f s, %d samples, %s" % (
                s["name"], r["seed"], rep["duration_s"], rep["samples"],
                ", ".join("%s %s" % (f, "CoM end %.4g m" % rep["filters"][f]["com_pos_err_final_m"]
                                     if rep["filters"][f]["present"] else "absent")
                          for f in hil_report.FILTERS)))
        for f in filters:
            m = s["filters"].get(f, {})
            for k in SUMMARY_METRICS:
                if k.startswith("nees.") and not has_cov[f]:
                    continue
                st = m.get(k)
                if not st or set(st.keys()) != {"mean", "min", "max", "std", "n"} or st["n"] != a.seeds:
                    fails.append("summary.json: %s %s %s: %r" % (s["name"], f, k, st))
    fails += mean_problems(summ, a.ahead, a.max_mean, a.min_mean)
    fails += gyro_problems(a.dir, summ, a.max_gyro_ratio)
    if fails:
        print("FAIL:\n  " + "\n  ".join(fails))
        return 1
    print("check_suite: %d scenarios x %d seeds: all checks passed" % (len(want), a.seeds))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
