#!/bin/sh
# est_latency.sh SIM ESTIMATOR MANGLE EVAL OUT
# The gyro lead from the source's meta_t ("imu_latency=S" in its options):
# the realistic simulator declares its IMU latency (one 5 ms step) and the
# ideal one none; the estimator node gives it to every filter. A value that
# is not a number of seconds within 0..0.1 is refused with a warning (no
# lead), a key that only ends in imu_latency is not the key. With the lead,
# every filter's angular velocity is nearer the truth on the gyro's axes and
# nothing else changes.
set -u
sim=$1 est=$2 mangle=$3 eval=$4 out=$5
fail() { echo "est_latency: FAIL: $*" >&2; exit 1; }
rm -rf "$out" && mkdir -p "$out" || exit 1
"$sim" --scenario walk --duration 4 --seed 2 --lcm-url memq:// --quiet --log "$out/real.lcmlog" ||
  fail "simulator (realistic)"
"$sim" --scenario walk --duration 1 --seed 2 --profile=ideal --lcm-url memq:// --quiet \
  --log "$out/ideal.lcmlog" || fail "simulator (ideal)"
run() { # run NAME LOG: the estimator on LOG, its stderr in NAME.log, estimates in NAME.est.lcmlog
  "$est" --lcm-url "file://$2?speed=0" --log "$out/$1.est.lcmlog" 2>"$out/$1.log" ||
    fail "estimator on $1"
}
lead() { # lead NAME WANT: the node took WANT s
  grep -q "gyro lead $2 s\$" "$out/$1.log" || { grep "run:" "$out/$1.log"; fail "$1: not a lead of $2 s"; }
}
run real "$out/real.lcmlog"
lead real 0.005
run ideal "$out/ideal.lcmlog"
lead ideal 0
i=0
for case in "imu_latency=nan:0:refused" "seed=1 imu_latency=0.2:0:refused" \
  "imu_latency=0.003x:0:refused" "imu_latency=:0:refused" "ximu_latency=0.01:0:" \
  "seed=1 imu_latency=0.01 x=1:0.01:" "imu_latency=0:0:"; do
  i=$((i + 1))
  opt=${case%%:*} rest=${case#*:}
  want=${rest%%:*} warn=${rest#*:}
  "$mangle" "$out/real.lcmlog" "$out/m$i.lcmlog" 0 0 --meta-options "$opt" >/dev/null ||
    fail "hil_log_mangle --meta-options '$opt'"
  run "m$i" "$out/m$i.lcmlog"
  lead "m$i" "$want"
  if [ -n "$warn" ]; then
    grep -q "imu_latency not a number" "$out/m$i.log" || fail "'$opt': no warning"
  else
    grep -q "imu_latency not a number" "$out/m$i.log" && fail "'$opt': a warning"
  fi
done
# the lead (real) against none (m7: imu_latency=0) on the same samples
"$eval" --quiet --out "$out/e_lead" "$out/real.est.lcmlog" && "$eval" --quiet --out "$out/e_none" "$out/m7.est.lcmlog" ||
  fail "qmb-eval"
/usr/bin/python3 - "$out/e_lead/report.json" "$out/e_none/report.json" <<'PY' || fail "the lead's effect"
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
bad = []
for f in ("qmb", "leg_odometry", "ukf"):
    fa, fb = a["filters"][f], b["filters"][f]
    for k in ("com_pos_err_final_m", "com_pos_err_rms_m", "tilt_err_rms_rad", "com_vel_err_rms_mps"):
        if fa[k] != fb[k]:
            bad.append("%s %s changed: %r -> %r" % (f, k, fb[k], fa[k]))
    ra = a["sensor_reference"]["gyro_vs_filters"][f]["ratio_to_gyro"]
    rb = b["sensor_reference"]["gyro_vs_filters"][f]["ratio_to_gyro"]
    for ax in ("x", "y"):
        if not ra[ax] < 0.9 * rb[ax]:
            bad.append("%s gyro ratio %s: %.3f with the lead, %.3f without" % (f, ax, ra[ax], rb[ax]))
    print("%s: gyro ratio x %.3f -> %.3f, y %.3f -> %.3f" % (f, rb["x"], ra["x"], rb["y"], ra["y"]))
for x in bad:
    print("FAIL:", x)
sys.exit(1 if bad else 0)
PY
echo "est_latency: ok"
