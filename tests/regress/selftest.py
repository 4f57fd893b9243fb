#!/usr/bin/python3
"""Self-test of the replay regression's comparison (tests/regress/README.md).

  selftest.py REFDIR NAME

Each case copies the references REFDIR/NAME_*.csv, changes one value in the
copy and checks what compare.compare_dirs says when the unchanged references
stand for the new outputs: a position moved by 2e-6 m and a quaternion
component by 2e-6 fail and name the field, the step and both values; a
position moved by 5e-7 m passes; a contact flipped in the every-step file, a
figure (CoM error RMS, 9 mm) moved by 3e-6, a missing row, a missing column
and a missing file fail; the references against themselves pass. Exit 0
when every case behaves, 1 otherwise.
"""
import os
import shutil
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import compare  # noqa: E402


def edit(path, row_seq, col, fn):
    with open(path) as f:
        lines = f.read().splitlines()
    head = lines[0].split(",")
    j = head.index(col)
    for i in range(1, len(lines)):
        r = lines[i].split(",")
        if r[0] == row_seq:
            old = r[j]
            r[j] = fn(r[j])
            lines[i] = ",".join(r)
            with open(path, "w") as f:
                f.write("\n".join(lines) + "\n")
            return old, r[j]
    raise SystemExit(f"selftest.py: no row {row_seq} in {path}")


def main():
    if len(sys.argv) != 3:
        print(__doc__.split("\n\n")[1], file=sys.stderr)
        return 2
    ref, name = sys.argv[1:]
    new = ref
    q = f"{name}_qmb.csv"
    cases = [  # (what, file, change, expect failure, words the message must hold)
        ("position +2e-6 m", q, ("100", "torso.pos_x", lambda v: repr(float(v) + 2e-6)), True,
         ["field torso.pos_x", "(seq) 100", "old ", "new "]),
        ("position +5e-7 m", q, ("100", "torso.pos_x", lambda v: repr(float(v) + 5e-7)), False, []),
        ("quaternion +2e-6", q, ("250", "torso.quat_y", lambda v: repr(float(v) + 2e-6)), True,
         ["field torso.quat_y", "(seq) 250"]),
        ("contact flipped", f"{name}_qmb_steps.csv",
         ("123", "contact_0", lambda v: "0" if v == "1" else "1"), True,
         ["field contact_0", "(seq) 123", "must be identical"]),
        ("figure +3e-6", f"{name}_figures.csv", None, True,
         ["figure filters.qmb.com_pos_err_rms_m"]),
        ("row missing", f"{name}_ukf.csv", "droprow", True, ["rows in the reference"]),
        ("file missing", f"{name}_leg_odometry.csv", "dropfile", True, ["not in the reference"]),
        ("column missing", q, "dropcol", True, ["columns differ"]),
    ]
    bad = 0
    for what, fname, change, fail, words in cases:
        tmp = tempfile.mkdtemp()
        try:
            for f in os.listdir(ref):
                if f.startswith(name + "_"):
                    shutil.copy(os.path.join(ref, f), tmp)
            path = os.path.join(tmp, fname)
            if change is None:  # the figure
                with open(path) as f:
                    lines = f.read().splitlines()
                key = "filters.qmb.com_pos_err_rms_m,"
                lines = [ln if not ln.startswith(key) else key + repr(float(ln[len(key):]) + 3e-6)
                         for ln in lines]
                with open(path, "w") as f:
                    f.write("\n".join(lines) + "\n")
            elif change == "droprow":
                with open(path) as f:
                    lines = f.read().splitlines()
                with open(path, "w") as f:
                    f.write("\n".join(lines[:-1]) + "\n")
            elif change == "dropcol":
                with open(path) as f:
                    lines = [ln.rsplit(",", 1)[0] for ln in f.read().splitlines()]
                with open(path, "w") as f:
                    f.write("\n".join(lines) + "\n")
            elif change == "dropfile":
                os.remove(path)
            else:
                edit(path, *change)
            problems, _, _ = compare.compare_dirs(tmp, new, name, 1.0)
        finally:
            shutil.rmtree(tmp)
        text = "\n".join(problems)
        ok = (bool(problems) == fail) and all(w in text for w in words)
        print(f"selftest.py: {what}: {'ok' if ok else 'WRONG'}"
              f" ({len(problems)} problems{': ' + problems[0] if problems else ''})")
        bad += not ok
    problems, _, _ = compare.compare_dirs(ref, new, name, 1.0)
    print(f"selftest.py: unchanged references: {'ok' if not problems else 'WRONG'}")
    bad += bool(problems)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
