#!/usr/bin/python3
"""Checks qmb-eval's output on the synthetic log of hil_synth_log.c (the
values built in there, see its header).

    check_eval_synth.py DIR [--plots] [--absent leg_odometry]

--absent F: the log was written without filter F, which must then be
reported as absent (present false, steps 0, every metric null).
"""
import csv
import json
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import hil_report  # noqa: E402

fails = []



def _rz(a):
    c, s = math.cos(a), math.sin(a)
    return [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]


def _rx(a):
    c, s = math.cos(a), math.sin(a)
    return [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]]


def _mul(A, B):
    return [[sum(A[i][k] * B[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def _tmulv(A, v):
    return [sum(A[k][i] * v[k] for k in range(3)) for i in range(3)]


def leg_torso_err(t):
    """the synthetic leg odometry's torso angular-velocity error in body axes
    at time t (hil_synth_log.c): R_est^T w_est - R_true^T w_true"""
    rt = _rz(0.1 * t)
    re = _mul(_rx(0.01), rt)
    wt = [0.0, 0.0, 0.1]
    we = [0.02, 0.0, 0.1]
    a, b = _tmulv(re, we), _tmulv(rt, wt)
    return [a[i] - b[i] for i in range(3)]

def near(name, got, want, tol=1e-6):
    if got is None or not math.isclose(got, want, rel_tol=tol, abs_tol=tol):
        fails.append("%s: got %r, want %r" % (name, got, want))


def main(argv):
    d = argv[1]
    plots = "--plots" in argv
    absent = argv[argv.index("--absent") + 1] if "--absent" in argv else None
    rep = json.load(open(os.path.join(d, "report.json")))
    fails.extend(hil_report.key_problems(rep))
    if rep["experiment"] != "walk":
        fails.append("experiment %r" % rep["experiment"])
    near("duration_s", rep["duration_s"], 5.0)
    near("distance_m", rep["distance_m"], 0.35)
    near("seed", rep["seed"], 42)
    near("samples", rep["samples"], 1001)
    lg = rep["log"]
    for k in ("decode_errors", "duplicates", "unmatched_estimates", "truth_seq_gaps", "resyncs",
              "bytes_skipped", "events_lost"):
        near("log " + k, lg[k], 0)
    ts = [k * 0.005 for k in range(1001)]
    F = rep["filters"]

    q = F["qmb"]
    near("qmb steps", q["steps"], 1000)
    near("qmb nan_steps", q["nan_steps"], 0)
    for k in ("com_pos_err_final_m", "com_pos_err_rms_m", "com_pos_err_max_m"):
        near("qmb " + k, q[k], 0.01)
    for k in ("rot_err_final_rad", "yaw_err_final_rad", "yaw_err_rms_rad", "tilt_err_rms_rad",
              "ang_vel_err_rms_radps"):
        near("qmb " + k, q[k], 0.0)
    near("qmb com_vel_err_rms_mps", q["com_vel_err_rms_mps"], 0.02)
    near("qmb step_ns_median", q["step_ns_median"], 100500)
    near("qmb step_ns_max", q["step_ns_max"], 101000)
    n = q["nees"]
    near("qmb nees steps", n["steps"], 1000)
    # the full 3x3 block: [[2,1,0],[1,2,0],[0,0,1]] 1e-4 and e = (0.01, 0, 0)
    # give 2/3 (the diagonal alone would give 1/2)
    near("qmb nees position mean", n["position"]["mean"], 2.0 / 3.0)
    near("qmb nees velocity mean", n["velocity"]["mean"], 1.0)
    near("qmb nees orientation mean", n["orientation"]["mean"], 0.0)
    near("qmb nees angular_velocity mean", n["angular_velocity"]["mean"], 0.0)
    for b in hil_report.BLOCKS:
        near("qmb nees %s share" % b, n[b]["share_within_bound"], 1.0)

    if absent != "leg_odometry":
        o = F["leg_odometry"]
        near("leg steps", o["steps"], 1001)
        near("leg nan_steps", o["nan_steps"], 0)
        for k in ("com_pos_err_final_m", "com_pos_err_rms_m", "com_pos_err_max_m"):
            near("leg " + k, o[k], 0.005)
        near("leg rot_err_final_rad", o["rot_err_final_rad"], 0.01)
        near("leg tilt_err_rms_rad", o["tilt_err_rms_rad"], 0.01)
        near("leg yaw_err_rms_rad", o["yaw_err_rms_rad"], 0.0)
        near("leg ang_vel_err_rms_radps", o["ang_vel_err_rms_radps"], 0.02)
        # body-frame error: the estimate (world error (0.02, 0, 0), torso
        # rolled by 0.01 rad about world x) in its own axes, less the truth
        # in the true axes of a torso yawed by 0.1 t
        ex = [leg_torso_err(t) for t in ts]
        ax = o["ang_vel_err_rms_axes_radps"]
        for i, name in enumerate("xyz"):
            near("leg ang vel %s (torso)" % name, ax[name],
                 math.sqrt(sum(e[i] ** 2 for e in ex) / len(ex)))
        near("leg step_ns_median", o["step_ns_median"], 500)
        if o["nees"]["has_cov"] is not False:
            fails.append("leg odometry: nees.has_cov %r" % o["nees"]["has_cov"])
        for b in hil_report.BLOCKS:
            for k in ("mean", "share_within_bound"):
                if o["nees"][b][k] is not None:
                    fails.append("leg odometry without covariance: nees %s %s = %r, want null" %
                                 (b, k, o["nees"][b][k]))
    else:
        o = F["leg_odometry"]
        if o["present"] is not False or o["steps"] != 0:
            fails.append("absent leg odometry: present %r steps %r" % (o["present"], o["steps"]))
        for k in ("com_pos_err_final_m", "com_pos_err_rms_m", "tilt_err_rms_rad", "step_ns_median"):
            if o[k] is not None:
                fails.append("absent leg odometry: %s = %r, want null" % (k, o[k]))

    b = F["ukf"]
    near("ukf steps", b["steps"], 1001)
    near("ukf nan_steps", b["nan_steps"], 1)
    near("ukf com_pos_err_final_m", b["com_pos_err_final_m"], 0.5)
    near("ukf com_pos_err_max_m", b["com_pos_err_max_m"], 0.5)
    ok = [t for k, t in enumerate(ts) if k != 700]
    near("ukf com_pos_err_rms_m", b["com_pos_err_rms_m"],
         math.sqrt(sum((0.1 * t) ** 2 for t in ok) / len(ok)))
    near("ukf rot_err_final_rad", b["rot_err_final_rad"], 0.2)
    near("ukf yaw_err_final_rad", b["yaw_err_final_rad"], 0.2)
    near("ukf yaw_err_rms_rad", b["yaw_err_rms_rad"], 0.2)
    near("ukf tilt_err_rms_rad", b["tilt_err_rms_rad"], 0.0)
    near("ukf ang_vel_err_rms_radps", b["ang_vel_err_rms_radps"], 0.3)
    near("ukf ang vel z (torso)", b["ang_vel_err_rms_axes_radps"]["z"], 0.3)
    near("ukf step_ns_median", b["step_ns_median"], 1000)
    n = b["nees"]
    pos = [4 * t * t for t in ok]
    near("ukf nees position mean", n["position"]["mean"], sum(pos) / len(pos))
    near("ukf nees position share", n["position"]["share_within_bound"],
         sum(1 for v in pos if v <= 7.814727903251178) / len(pos))
    near("ukf nees orientation mean", n["orientation"]["mean"], 4.0)
    near("ukf nees velocity mean", n["velocity"]["mean"], 0.0)
    near("ukf nees angular_velocity mean", n["angular_velocity"]["mean"], 3.0)

    g = rep["sensor_reference"]
    if g["gyro_axes"] != ["x", "y"]:
        fails.append("gyro axes %r" % g["gyro_axes"])
    near("gyro rest end", g["gyro_rest_end_s"], 0.4)
    near("gyro rest samples x", g["gyro_rest_samples"]["x"], 80)
    near("gyro rest mean x", g["gyro_rest_mean_radps"]["x"], 0.01)
    near("gyro rest mean y", g["gyro_rest_mean_radps"]["y"], -0.02)
    near("gyro err rms x", g["gyro_err_rms_radps"]["x"], 0.003)
    near("gyro err rms y", g["gyro_err_rms_radps"]["y"], 0.004 * math.sqrt(901 / 1001))
    if g["gyro_err_rms_radps"]["z"] is not None:
        fails.append("gyro z is not measured, yet its error is %r" % g["gyro_err_rms_radps"]["z"])
    near("gyro vs qmb x", g["gyro_vs_filters"]["qmb"]["ang_vel_err_rms_radps"]["x"], 0.0)
    if absent != "leg_odometry":
        near("gyro vs leg x", g["gyro_vs_filters"]["leg_odometry"]["ratio_to_gyro"]["x"],
             math.sqrt(sum(leg_torso_err(t)[0] ** 2 for t in ts) / len(ts)) / 0.003)

    rows = list(csv.DictReader(open(os.path.join(d, "errors.csv"))))
    if len(rows) != 1001:
        fails.append("csv rows %d" % len(rows))
    else:
        if rows[500]["qmb_valid"] != "0":
            fails.append("row 500 qmb_valid %r" % rows[500]["qmb_valid"])
        if rows[700]["ukf_valid"] != "2":
            fails.append("row 700 ukf_valid %r" % rows[700]["ukf_valid"])
        near("csv yaw err", float(rows[100]["ukf_rot_err_yaw"]), 0.2)
        near("csv t", float(rows[1000]["t"]), 5.0)
        near("csv gyro err x", abs(float(rows[10]["gyro_err_x"])), 0.003)
        near("csv qmb nees pos", float(rows[10]["qmb_nees_pos"]), 2.0 / 3.0)
        if rows[10]["gyro_err_z"] != "":
            fails.append("csv gyro_err_z %r, want empty" % rows[10]["gyro_err_z"])
        if absent != "leg_odometry":
            near("csv leg torso x", float(rows[200]["leg_odometry_angvel_err_tx"]),
                 leg_torso_err(1.0)[0])
            if rows[10]["leg_odometry_nees_pos"] != "":
                fails.append("csv leg_odometry_nees_pos %r, want empty" %
                             rows[10]["leg_odometry_nees_pos"])
    if plots:
        for png in ("position", "rotation", "speed", "angular_speed", "overview"):
            p = os.path.join(d, png + ".png")
            if not (os.path.exists(p) and os.path.getsize(p) > 1000):
                fails.append("plot %s missing" % p)
    if fails:
        print("FAIL:\n  " + "\n  ".join(fails))
        return 1
    print("evaluator on the synthetic log: all checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
