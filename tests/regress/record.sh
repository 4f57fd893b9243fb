#!/bin/sh
# record.sh BUILD - records the two simulator logs of the replay regression
# (tests/regress/README.md) into tests/data/regress_{walk,collision}.lcmlog.gz,
# the walk's sensor dump regress_walk.qmbsdmp and its true start pose
# regress_walk.start with BUILD's qmb-sim, and prints the commit they were
# made with. The logs
# are byte-identical for the same simulator and options (seeded). After a new
# recording the references must be regenerated (regress_update).
set -eu
[ $# -eq 1 ] || { echo "usage: tests/regress/record.sh BUILD" >&2; exit 2; }
build=$1
here=$(cd "$(dirname "$0")/../.." && pwd)
sim=$build/tools/sim/qmb-sim
[ -x "$sim" ] || { echo "record.sh: no $sim" >&2; exit 1; }
data=$here/tests/data
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$sim" --scenario walk --duration 2.5 --seed 1 --lcm-url memq:// --quiet \
  --log "$tmp/regress_walk.lcmlog" --dump-sensors "$data/regress_walk.qmbsdmp" \
  --csv "$tmp/regress_walk.csv"
# the true torso frame pose of the first sample: the start of qmb-regress-step
awk -F, '/^#/ { next } !h { for (i = 1; i <= NF; i++) c[$i] = i; h = 1; next }
  { print $c["truth_px"] "," $c["truth_py"] "," $c["truth_pz"] "," $c["truth_qw"] "," \
          $c["truth_qx"] "," $c["truth_qy"] "," $c["truth_qz"]; exit }' \
  "$tmp/regress_walk.csv" >"$data/regress_walk.start"
echo "record.sh: $data/regress_walk.qmbsdmp, start pose $(cat "$data/regress_walk.start")"
"$sim" --scenario collision --impact-time 1.5 --duration 2.5 --seed 1 --lcm-url memq:// \
  --quiet --log "$tmp/regress_collision.lcmlog"
for n in walk collision; do
  gzip -9 -n -c "$tmp/regress_$n.lcmlog" >"$data/regress_$n.lcmlog.gz"
  echo "record.sh: $data/regress_$n.lcmlog.gz ($(wc -c <"$data/regress_$n.lcmlog.gz") bytes)"
done
echo "record.sh: made with commit $(git -C "$here" rev-parse HEAD)$(git -C "$here" diff --quiet HEAD -- src include tools || echo ' (with local changes)')"
