#!/usr/bin/python3
"""qmb-hil's option parsing: a missing or bad value is a usage error (exit 2,
a message naming the option), never a hang and never a run.

    check_hil_cli.py QMB_HIL
"""
import subprocess
import sys

CASES = [
    # arguments, text the message must hold
    (["--out"], "--out needs a value"),
    (["--experiment", "walk", "--seed"], "--seed needs a value"),
    (["--out", ""], "--out needs a folder"),
    (["--seed", "1.5"], "not an integer"),
    (["--seed", "-3"], "not in"),
    (["--duration", "nan"], "not a number"),
    (["--duration", "1e999"], "not in"),
    (["--duration", "0"], "not in"),
    (["--impact-time", "eight"], "not a number"),
    (["--experiment", "run"], "--experiment walk|collision"),
    (["--mode", "udp"], "--mode auto|netns|replay"),
    (["--lockstep", "0"], "not in"),
    (["--suite", "huge"], "--suite full|short"),
    (["--suite", "short", "--jobs", "0"], "not in"),
    (["--suite", "short", "--scenarios", "walk,moonwalk"], "no scenario 'moonwalk'"),
    (["--jobs", "2"], "belong to --suite"),
    (["--seeds", "1,2"], "belong to --suite"),
    (["--suite", "short", "--seeds", "1,x"], "not a list of seeds"),
    (["--suite", "short", "--seeds", ""], "not a list of seeds"),
    (["--frobnicate"], "unknown option --frobnicate"),
]


def main(argv):
    tool = argv[1]
    fails = []
    for args, text in CASES:
        try:
            p = subprocess.run([tool] + args, capture_output=True, text=True, timeout=10)
        except subprocess.TimeoutExpired:
            fails.append("%s: no answer within 10 s (hangs)" % " ".join(args))
            continue
        out = p.stdout + p.stderr
        print("qmb-hil %s -> exit %d: %s" % (" ".join(args), p.returncode,
                                             out.strip().splitlines()[0] if out.strip() else ""))
        if p.returncode != 2:
            fails.append("%s: exit %d, want 2" % (" ".join(args), p.returncode))
        if text not in out:
            fails.append("%s: the message does not say %r" % (" ".join(args), text))
    p = subprocess.run([tool, "--help"], capture_output=True, text=True, timeout=10)
    if p.returncode != 0 or "--suite" not in p.stdout:
        fails.append("--help: exit %d or no --suite in the text" % p.returncode)
    if fails:
        print("FAIL:\n  " + "\n  ".join(fails))
        return 1
    print("check_hil_cli: all %d cases refused as they should be" % len(CASES))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
