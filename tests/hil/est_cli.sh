#!/bin/sh
# est_cli.sh PROGRAM NAME
# Bad command lines exit 2 with a message naming the program; --help exits 0
# and lists every option. NAME: qmb-estimator or qmb-replay.
set -u
prog=$1 name=$2
fail() { echo "est_cli: FAIL: $*" >&2; exit 1; }
bad() { # args... : must exit 2 with "NAME: ..." on stderr, nothing on stdout
  out=$("$prog" "$@" 2>/tmp/est_cli.$$) && { rm -f /tmp/est_cli.$$; fail "$* was accepted"; }
  rc=$?
  msg=$(cat /tmp/est_cli.$$)
  rm -f /tmp/est_cli.$$
  [ $rc -eq 2 ] || fail "$*: exit $rc (want 2): $msg"
  case "$msg" in "$name: "*) ;; *) fail "$*: no message from $name: '$msg'" ;; esac
  [ -z "$out" ] || fail "$*: wrote to stdout"
  echo "  $* -> $(echo "$msg" | head -n 1)"
}
common_bad() {
  bad --bogus
  bad --model nope "$@"
  bad --start-pose 1,2,3 "$@"
  bad --start-pose 0,0,0.3,2,0,0,0 "$@"
  bad --start-pose 0,0,0.3,1,0,0,abc "$@"
  bad --start-pose 0,0,nan,1,0,0,0 "$@"
  bad --start-pose 0,0,0.3,1,0,0,0,7 "$@"
}
case "$name" in
qmb-estimator)
  bad --idle-timeout abc
  bad --idle-timeout -1
  bad --idle-timeout nan
  bad --idle-timeout ""
  bad --startup-timeout inf
  bad --startup-timeout 1e400
  bad --startup-timeout 5s
  bad stray-argument
  bad --log
  common_bad
  help=$("$prog" --help) || fail "--help exit $?"
  for o in --lcm-url --log --model --start-pose --idle-timeout --startup-timeout --progress \
    --help nao nao_full; do
    echo "$help" | grep -q -- "$o" || fail "--help does not mention $o"
  done
  ;;
qmb-replay)
  bad
  bad /nonexistent/a.csv /nonexistent/b.csv
  bad --out
  bad --dt abc x.csv
  bad --dt 0 x.csv
  bad --dt -0.005 x.csv
  bad --format pdf x.csv
  bad --imu-latency -0.001 x.csv
  bad --imu-latency 0.2 x.csv
  bad --imu-latency nan x.csv
  common_bad x.csv
  help=$("$prog" --help) || fail "--help exit $?"
  for o in --out --model --start-pose --format --dt --imu-latency --no-plots --keep --help nao nao_full \
    "qmb-csv 1" errors.csv report.json estimates.csv; do
    echo "$help" | grep -q -- "$o" || fail "--help does not mention $o"
  done
  ;;
*) fail "unknown program $name" ;;
esac
echo "est_cli: ok ($name)"
