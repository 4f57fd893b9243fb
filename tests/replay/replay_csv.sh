#!/bin/sh
# replay_csv.sh SIM REPLAY LCM2CSV OUT
# qmb-replay on one simulator run three ways - its LCM log, the same run as a
# CSV log (layout v1), and that CSV with time stamps jittered by up to 1 ms -
# must give the same figures; a CSV without truth gives estimates only (with
# --start-pose), and fails without it; malformed lines are reported with
# their line numbers and skipped, gaps and negative force readings counted.
set -u
sim=$1 replay=$2 lcm2csv=$3 out=$4
here=$(cd "$(dirname "$0")" && pwd)
py=/usr/bin/python3
fail() { echo "replay_csv: FAIL: $*" >&2; exit 1; }
rm -rf "$out" && mkdir -p "$out" || exit 1
"$sim" --profile ideal --scenario walk --duration 5 --seed 3 --lcm-url memq:// --quiet --log "$out/sim.lcmlog" ||
  fail "simulator"
"$lcm2csv" "$out/sim.lcmlog" "$out/plain.csv" >/dev/null || fail "lcm2csv"
"$lcm2csv" --jitter 0.001 --seed 5 "$out/sim.lcmlog" "$out/jitter.csv" >/dev/null || fail "lcm2csv"
"$lcm2csv" --no-truth "$out/sim.lcmlog" "$out/notruth.csv" >/dev/null || fail "lcm2csv"
for r in lcm:sim.lcmlog plain:plain.csv jitter:jitter.csv; do
  name=${r%%:*} file=${r#*:}
  plots=--no-plots
  [ "$name" = lcm ] && plots= # the figures once
  "$replay" --out "$out/$name" $plots "$out/$file" >"$out/$name.out" 2>"$out/$name.err" ||
    { cat "$out/$name.err"; fail "$name: exit $?"; }
  for f in errors.csv report.json estimates.csv replay.json; do
    [ -s "$out/$name/$f" ] || fail "$name: no $f"
  done
done
ls "$out"/lcm/*.png >/dev/null 2>&1 || fail "no figures"
# the same figures (tolerances stated in tools/replay/README.md)
$py "$here/replay_compare.py" "$out/lcm" "$out/plain" 0.001 0.05 1e-6 || fail "CSV vs LCM"
$py "$here/replay_compare.py" "$out/lcm" "$out/jitter" 0.002 0.1 0.1 || fail "jittered CSV vs LCM"
grep -q "uneven intervals" "$out/jitter.err" || fail "no count of uneven intervals"

# without truth: estimates only, and only with a start pose
"$replay" --out "$out/nt0" --no-plots "$out/notruth.csv" 2>"$out/nt0.err" &&
  fail "no truth and no --start-pose was accepted"
grep -q "start-pose" "$out/nt0.err" || fail "no hint at --start-pose"
pose=$($py - "$out/plain.csv" <<'PY'
import csv, sys
rows = csv.DictReader(l for l in open(sys.argv[1]) if not l.startswith('#'))
r = next(rows)
print(','.join(r[k] for k in ['truth_px', 'truth_py', 'truth_pz', 'truth_qw', 'truth_qx', 'truth_qy', 'truth_qz']))
PY
)
"$replay" --out "$out/nt" --no-plots --start-pose "$pose" "$out/notruth.csv" >"$out/nt.out" 2>"$out/nt.err" ||
  { cat "$out/nt.err"; fail "no-truth run: exit $?"; }
[ -s "$out/nt/estimates.csv" ] || fail "no estimates.csv without truth"
[ ! -e "$out/nt/errors.csv" ] && [ ! -e "$out/nt/report.json" ] || fail "errors without truth"
[ "$(wc -l <"$out/nt/estimates.csv")" -eq 3001 ] || fail "not 3 x 1000 estimates without truth"

# malformed lines, a gap, negative force readings
$py - "$out/plain.csv" "$out/bad.csv" <<'PY'
import sys
lines = open(sys.argv[1]).read().split('\n')
hdr = lines[4].split(',')
fsr = hdr.index('fsr:fsr_l_fl')
def edit(n, f):  # n: 1-based line number
    lines[n - 1] = f(lines[n - 1])
def field(i, v):
    def g(l):
        x = l.split(','); x[i] = v; return ','.join(x)
    return g
edit(100, field(3, 'abc'))                        # not a number
edit(200, lambda l: l.rsplit(',', 1)[0])          # a field short
t299 = float(lines[298].split(',')[0])
edit(300, field(0, '%.9f' % (t299 - 0.001)))      # time going back
edit(400, field(1, 'inf'))                        # not finite
for n in range(600, 611):
    edit(n, field(fsr, '-0.5'))                   # negative readings (offsets)
del lines[499:519]                                # 20 rows missing (lines 500-519)
open(sys.argv[2], 'w').write('\n'.join(lines))
PY
"$replay" --out "$out/bad" --no-plots "$out/bad.csv" >"$out/bad.out" 2>"$out/bad.err" ||
  { cat "$out/bad.err"; fail "malformed run: exit $?"; }
grep "line [0-9]*:" "$out/bad.err"
for l in "line 100: malformed: column acc_z: 'abc'" "line 200: malformed:" "line 300: time" \
  "line 400: malformed: column acc_x: 'inf'"; do
  grep -q "$l" "$out/bad.err" || fail "not reported: $l"
done
$py - "$out/bad/replay.json" "$out/bad/report.json" <<'PY' || fail "counts"
import json, sys
r = json.load(open(sys.argv[1]))
want = {'malformed_lines': 3, 'time_not_increasing': 1, 'samples': 976, 'gaps': 5,
        'missing_samples': 24, 'negative_force_readings': 11}
bad = {k: (r[k], v) for k, v in want.items() if r[k] != v}
print('replay.json:', {k: r[k] for k in want})
f = json.load(open(sys.argv[2]))['filters']
steps = {k: f[k]['steps'] for k in f}
print('estimates:', steps)
sys.exit(1 if bad or any(v != 976 for v in steps.values()) else 0)
PY
# a CSV log's IMU latency (--imu-latency): the filters' gyro lead; an LCM log declares its own
"$replay" --out "$out/lat" --no-plots --imu-latency 0.005 "$out/plain.csv" >/dev/null 2>"$out/lat.err" ||
  { cat "$out/lat.err"; fail "--imu-latency: exit $?"; }
grep -q "gyro lead 0.005 s" "$out/lat/estimator.log" || fail "--imu-latency is not the filters' gyro lead"
grep -q "gyro lead 0 s" "$out/plain/estimator.log" || fail "a gyro lead without --imu-latency"
"$replay" --out "$out/lat2" --no-plots --imu-latency 0.005 "$out/sim.lcmlog" >/dev/null 2>"$out/lat2.err" &&
  fail "--imu-latency with an LCM log was accepted"
grep -q "meta_t declares it" "$out/lat2.err" || fail "no reason given for refusing --imu-latency"
echo "replay_csv: ok"
