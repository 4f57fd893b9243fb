#!/usr/bin/python3
"""check_selftest.py - run geode_estimate.py on geode-selftest (3 steps of a
100-iteration loop: fld, fmul, fadd, fdiv, fsqrt, fstp, dec, jnz) and check
the counts: exact per-mnemonic counts, cycles = 100 x (1+11+6+47+54+1+1+1)
plus a few instructions of marker glue, identical steps; and the bounds of
what the table ignores on it: x87 add/mul re-weighted to 3/4 takes exactly
100 x (3 + 7) cycles off, 100 conditional branches per step, the bimodal
predictor mispredicts 2, 1, 1 (first entry and exit, then the exit only),
the same few cache lines every step, each charged the miss cost.
  check_selftest.py ESTIMATE PLUGIN SELFTEST"""
import json
import os
import subprocess
import sys
import tempfile

est, plugin, exe = sys.argv[1:4]
with tempfile.TemporaryDirectory() as tmp:
    js = os.path.join(tmp, "r.json")
    subprocess.run([sys.executable, est, "--plugin", plugin, "--json", js, "--bpred",
                    "--branch-penalty", "8", "--lines", "--miss-cycles", "60",
                    "--alt-cost", "fast=fi?(add|sub|subr)[slp]?:3;fi?mul[slp]?:4", exe],
                   check=True)
    with open(js) as f:
        r = json.load(f)
fails = []
if r["steps"] != 3:
    fails.append("steps %d != 3" % r["steps"])
if len(set(r["per_step_cycles"])) != 1:
    fails.append("steps differ: %s" % r["per_step_cycles"])
mn = {m["mnemonic"]: m["instr_mean"] for m in r["mnemonics"]}
for k in ("fmul", "fadd", "fsqrt"):
    if mn.get(k) != 100:
        fails.append("%s executed %s times, not 100" % (k, mn.get(k)))
div = sum(v for k, v in mn.items() if k.startswith("fdiv"))
if div != 100:
    fails.append("fdiv* executed %s times, not 100" % div)
loop = 100 * (1 + 11 + 6 + 47 + 54 + 1 + 1 + 1)
if not (loop + 3 <= r["cycles_worst"] <= loop + 12):
    fails.append("cycles %d not in [%d, %d]" % (r["cycles_worst"], loop + 3, loop + 12))
if not (803 <= r["instr_worst"] <= 812):
    fails.append("instructions %d not in [803, 812]" % r["instr_worst"])
if r["unknown_instr"]:
    fails.append("%d instructions outside the disassembly" % r["unknown_instr"])
fast = r["alt_costs"]["fast"]["cycles_worst"]
if fast != r["cycles_worst"] - 1000:
    fails.append("re-weighted cycles %d != %d - 1000" % (fast, r["cycles_worst"]))
if r["branches"]["cond_branches_max"] != 100:
    fails.append("%d conditional branches, not 100" % r["branches"]["cond_branches_max"])
if r["per_step_mispredicted"] != [2, 1, 1]:
    fails.append("mispredicted per step %s, not [2, 1, 1]" % r["per_step_mispredicted"])
ln = r["per_step_lines"]
if len({tuple(x) for x in ln}) != 1 or not (1 <= ln[0][0] <= 6 and 1 <= ln[0][1] <= 4):
    fails.append("lines per step (code, data) %s: not the same few every step" % ln)
if r["lines"]["cycles_worst"] != r["cycles_worst"] + 60 * sum(ln[0]):
    fails.append("cold cycles %d != %d + 60 x %d" % (r["lines"]["cycles_worst"],
                                                     r["cycles_worst"], sum(ln[0])))
for f in fails:
    print("FAIL: " + f)
print("counter self-test: %d instructions, %d cycles per step" % (r["instr_worst"],
                                                                  r["cycles_worst"]))
sys.exit(1 if fails else 0)
