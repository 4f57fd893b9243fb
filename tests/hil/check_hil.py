#!/usr/bin/python3
"""Assertions of the host-in-the-loop integration tests, read from the
output folder of qmb-hil (report.json, errors.csv).

    check_hil.py walk DIR [options]
    check_hil.py collision DIR --walk WALK_DIR --impact T [options]

Every run:
  - report.json has exactly the documented keys, for all three filters
    (qmb, leg_odometry, ukf), NEES and the gyro reference included;
  - every filter of --filters (default qmb,leg_odometry,ukf) is present, no
    estimate of it has a non-finite value (nan_steps == 0) and it answered
    every truth sample (steps == rows of errors.csv);
  - every --max FILTER.METRIC=V holds (value <= V) and every --min (>= V);
    METRIC is a key of report.json's filters.FILTER, nested keys with dots
    (qmb.nees.position.mean). No limit is built in: the test definitions
    give them.
  - every --less A,B holds: metric A below metric B (both FILTER.METRIC).
collision (experiment 2), recovery after the impact at T (the collision
scenario's --impact-time), judged on what the sensors observe: for the CoM
velocity error and the torso's tilt error, with r_c(t) the RMS over
[t, t + 0.25 s] in the collision run and r_w(t) the same in the walk run of
the same seed, t_peak the window of the largest r_c in [T, T + 2 s] and
t_back the first window at or after t_peak with r_c(t) < 2 r_w(t):
  t_back <= T + 2 s (velocity), T + 3.5 s (tilt)
i.e. soon after the impact QMB's velocity and tilt are back under twice
their walk errors. The CoM position is not: a push that makes the feet slip
moves the robot where no sensor of the NAO sees it (no absolute position
reference), so its error at the end is only bounded: at most the walk run's
plus --slip-extra (m, default 0.05).
"""
import argparse
import csv
import json
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import hil_report  # noqa: E402

RECOVERY_S = 2.0
# the tilt comes back as the anchors' tilt follows the accelerometer (their
# random walk, opt.slip_tilt): measured 2.8 s on the twin (seed 1)
TILT_RECOVERY_S = 3.5
WINDOW_S = 0.25


def load(d):
    rep = json.load(open(os.path.join(d, "report.json")))
    rows = list(csv.DictReader(open(os.path.join(d, "errors.csv"))))
    return rep, rows


def qmb_series(rows, key):
    out = {}
    for r in rows:
        if r["qmb_valid"] == "1":
            out[int(r["seq"])] = (float(r["t"]), float(r[key]))
    return out


def window_rms(both, t0):
    v = [x for t, x in both if t0 <= t < t0 + WINDOW_S]
    return math.sqrt(sum(x * x for x in v) / len(v)) if v else float("nan")


def recovery(rows, walk_dir, impact, slip_extra, fails):
    _, wrows = load(walk_dir)
    for key, name, within in (("qmb_vel_err", "CoM velocity", RECOVERY_S),
                              ("qmb_tilt_err", "tilt", TILT_RECOVERY_S)):
        ec, ew = qmb_series(rows, key), qmb_series(wrows, key)
        seqs = [s for s in sorted(ec) if s in ew]
        c = [ec[s] for s in seqs]
        w = [(ec[s][0], ew[s][1]) for s in seqs]
        starts = [t for t, _ in c if impact <= t <= impact + within]
        if not starts:
            fails.append("no sample in [impact, impact + 2 s] matched in both runs")
            return
        rc = {t: window_rms(c, t) for t, _ in c if t >= impact}
        t_peak = max(starts, key=lambda t: rc[t])
        t_back = next((t for t in sorted(rc) if t >= t_peak and rc[t] < 2 * window_rms(w, t)),
                      None)
        print("  impact at %.2f s: QMB %s error (0.25 s RMS) peak %.4f at %.2f s (walk %.4f); "
              "back under 2x the walk's at %s s" %
              (impact, name, rc[t_peak], t_peak, window_rms(w, t_peak),
               "%.3f" % t_back if t_back is not None else "never"))
        if t_back is None or t_back > impact + within:
            fails.append("QMB %s not back under 2x its walk error within %g s of the impact "
                         "(back at %s s)" % (name, within, t_back))
    ec, ew = qmb_series(rows, "qmb_pos_err"), qmb_series(wrows, "qmb_pos_err")
    last = max(s for s in ec if s in ew)
    e_end, w_end = ec[last][1], ew[last][1]
    print("  CoM position error at the end %.4f m (walk %.4f m, bound %.4f m)" %
          (e_end, w_end, w_end + slip_extra))
    if not e_end <= w_end + slip_extra:
        fails.append("QMB CoM error at the end %.4f m above the walk's %.4f m + %.3f m" %
                     (e_end, w_end, slip_extra))


def less_problems(rep, pairs):
    fails = []
    for text in pairs:
        a, sep, b = text.partition(",")
        try:
            va, vb = hil_report.lookup(rep, a), hil_report.lookup(rep, b)
        except KeyError as e:
            fails.append("--less %s: no metric %s in report.json" % (text, e))
            continue
        if not all(isinstance(v, (int, float)) and math.isfinite(v) for v in (va, vb)):
            fails.append("--less %s: %s = %r, %s = %r (not both numbers)" % (text, a, va, b, vb))
        elif not va < vb:
            fails.append("%s = %.6g is not below %s = %.6g (--less)" % (a, va, b, vb))
        else:
            print("  ok: %s = %.6g below %s = %.6g" % (a, va, b, vb))
    return fails


def gyro_ratio_problems(rep, ratios):
    fails = []
    ref = rep.get("sensor_reference") or {}
    for f, limit in ratios:
        got = ((ref.get("gyro_vs_filters") or {}).get(f) or {}).get("ratio_to_gyro")
        axes = ref.get("gyro_axes") or []
        if not got or not axes:
            fails.append("--gyro-ratio %s: no gyro reference in report.json" % f)
            continue
        for ax in axes:
            v = got.get(ax)
            if not isinstance(v, (int, float)) or not math.isfinite(v):
                fails.append("--gyro-ratio %s: axis %s has no ratio (%r)" % (f, ax, v))
            elif not v <= limit:
                fails.append("%s: angular-velocity error on gyro axis %s is %.3f x the raw "
                             "gyro's, above %.3f (--gyro-ratio)" % (f, ax, v, limit))
            else:
                print("  ok: %s on gyro axis %s: %.3f x the raw gyro (<= %.3f)" % (f, ax, v, limit))
    return fails


def main(argv):
    ap = argparse.ArgumentParser(description="checks of a qmb-hil run")
    ap.add_argument("experiment", choices=("walk", "collision"))
    ap.add_argument("dir")
    ap.add_argument("--walk", help="the walk run of the same seed (collision)")
    ap.add_argument("--impact", type=float, help="impact time (collision)")
    ap.add_argument("--slip-extra", type=float, default=0.05,
                    help="collision: CoM error at the end at most the walk's plus this (m)")
    ap.add_argument("--filters", default=",".join(hil_report.FILTERS),
                    help="filters that must be present and answer every sample")
    ap.add_argument("--max", action="append", default=[], metavar="FILTER.METRIC=V")
    ap.add_argument("--min", action="append", default=[], metavar="FILTER.METRIC=V")
    ap.add_argument("--less", action="append", default=[], metavar="A,B")
    ap.add_argument("--gyro-ratio", action="append", default=[], metavar="FILTER=V",
                    help="the filter's torso angular-velocity error on every gyro axis at "
                         "most V times the raw gyro's (sensor_reference)")
    a = ap.parse_args(argv[1:])
    try:
        maxima = [hil_report.parse_limit(x) for x in a.max]
        ratios = [hil_report.parse_limit(x) for x in a.gyro_ratio]
        minima = [hil_report.parse_limit(x) for x in a.min]
    except ValueError as e:
        ap.error(str(e))
    filters = [f for f in a.filters.split(",") if f]
    for f in filters:
        if f not in hil_report.FILTERS:
            ap.error("--filters: unknown filter %s" % f)
    if a.experiment == "collision" and (a.walk is None or a.impact is None):
        ap.error("collision needs --walk and --impact")

    rep, rows = load(a.dir)
    print("check_hil: %s run in %s: %s s, CoM travelled %s m" %
          (a.experiment, a.dir, rep.get("duration_s"), rep.get("distance_m")))
    fails = hil_report.key_problems(rep)
    if not fails:
        for f in hil_report.FILTERS:
            r = rep["filters"][f]
            print("  %-13s %s: estimates %d of %d samples, CoM error at end %s m" %
                  (f, "present" if r["present"] else "ABSENT", r["steps"], len(rows),
                   r["com_pos_err_final_m"]))
        fails += hil_report.coverage_problems(rep, filters, len(rows))
        fails += hil_report.limit_problems(rep, maxima, minima)
        fails += less_problems(rep, a.less)
        fails += gyro_ratio_problems(rep, ratios)
        if a.experiment == "collision":
            recovery(rows, a.walk, a.impact, a.slip_extra, fails)
    if fails:
        print("FAIL:\n  " + "\n  ".join(fails))
        return 1
    print("check_hil: %s: all checks passed" % a.experiment)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
