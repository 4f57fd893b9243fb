#!/usr/bin/python3
"""geode_estimate.py - deterministic Geode LX 800 time estimate of a workload.

Runs a statically linked, non-PIE 32-bit workload (built with
port/toolchain-geode.cmake) under user-mode QEMU with the qmb_icount TCG
plugin, which counts every executed instruction by address; the workload calls
two marker functions (default qmb_geode_step_begin / qmb_geode_step_end)
around every step it measures. Each executed instruction is weighted by the
cost table geode_cost.tsv (mnemonics from `objdump -d` of the same binary;
libc and libm are counted too, the binary is static). The figure is an
estimate: QEMU is the counter, the cost table the clock. Output: per step
instructions and cycles, the median and the worst step, milliseconds at
500 MHz, and where the cycles go (per function, per mnemonic).

  geode_estimate.py --plugin libqmb_icount.so WORKLOAD [ARGS...]
        [--json FILE] [--top N] [--mhz 500] [--cost-table geode_cost.tsv]

The workload's own stdout lines of the form "key value" (numbers) are
collected into the JSON under "workload".

What the cost table ignores, bounded from the same run:
  --alt-cost LABEL=PATTERN:CYCLES[;PATTERN:CYCLES...]  (repeatable) re-weights
      the same counts with these rows put before the table (e.g. x87 add and
      multiply at other latencies): "alt_costs" {LABEL: median, worst};
  --branch-penalty C: every executed conditional branch charged C more
      cycles, as if all were mispredicted: "branches";
  --bpred: the plugin simulates a bimodal predictor (a 2-bit counter per
      branch address, unlimited table) and each step's mispredictions are
      charged --branch-penalty cycles: "bpred" (an estimate, not a bound);
  --lines with --miss-cycles C: the plugin records the distinct 32-byte code
      and data lines each step touches, and every one is charged C cycles, as
      if the caches were flushed before each step: "lines" (cold figure).
"""
import argparse
import json
import os
import re
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
PREFIXES = {"rep", "repz", "repe", "repnz", "repne", "lock", "data16", "data32", "addr16",
            "addr32", "cs", "ds", "es", "ss", "fs", "gs", "notrack", "bnd", "xacquire",
            "xrelease"}
WAIT_FORMS = {"fstcw", "fstsw", "fstenv", "fsave", "fclex", "finit"}
# conditional branches (AT&T mnemonics as objdump prints them)
COND_BRANCH = re.compile(r"(j(?!mp)[a-z]+|loop[a-z]*)\Z")


def load_cost_table(path):
    rows = []
    with open(path) as f:
        for line in f:
            line = line.split("#", 1)[0].strip()
            if not line:
                continue
            parts = line.split()
            if len(parts) < 2:
                raise SystemExit("%s: bad row %r" % (path, line))
            rows.append((re.compile(parts[0] + r"\Z"), int(parts[1]), parts[0]))
    return rows


def parse_alt_cost(spec):
    """LABEL=PATTERN:CYCLES[;PATTERN:CYCLES...] -> (label, rows)"""
    label, eq, body = spec.partition("=")
    if not eq or not label or not body:
        raise ValueError("bad --alt-cost %r (LABEL=PATTERN:CYCLES;...)" % spec)
    rows = []
    for item in body.split(";"):
        pat, colon, cyc = item.rpartition(":")
        if not colon or not pat or not re.fullmatch(r"[0-9]+", cyc):
            raise ValueError("bad --alt-cost row %r (PATTERN:CYCLES)" % item)
        try:
            rows.append((re.compile(pat + r"\Z"), int(cyc), pat))
        except re.error as e:
            raise ValueError("bad --alt-cost pattern %r: %s" % (pat, e))
    return label, rows


def cost_of(rows, mnem):
    for rx, cyc, _ in rows:
        if rx.match(mnem):
            return cyc
    return 1


def symbols(binary, names):
    out = subprocess.run(["nm", binary], check=True, capture_output=True, text=True).stdout
    found = {}
    for line in out.splitlines():
        p = line.split()
        if len(p) == 3 and p[2] in names:
            found[p[2]] = int(p[0], 16)
    for n in names:
        if n not in found:
            raise SystemExit("geode_estimate: symbol %s not in %s" % (n, binary))
    return found


def disassemble(binary):
    """({addr: (mnemonic, function)}, [(call addr, target, return site)],
    [(jmp addr, target, function)]) for the binary"""
    out = subprocess.run(["objdump", "-d", "--no-show-raw-insn", "-w", binary], check=True,
                         capture_output=True, text=True).stdout
    insns, calls, jmps = {}, [], []
    func = "?"
    fre = re.compile(r"^([0-9a-f]+) <(.*)>:$")
    last_call = None
    for line in out.splitlines():
        m = fre.match(line)
        if m:
            func = m.group(2)
            continue
        if not line.startswith(" ") or ":\t" not in line:
            continue
        a, _, rest = line.partition(":\t")
        try:
            addr = int(a.strip(), 16)
        except ValueError:
            continue
        if last_call is not None:
            calls.append((last_call[0], last_call[1], addr))
            last_call = None
        toks = rest.split()
        while len(toks) > 1 and toks[0] in PREFIXES:
            toks = toks[1:]
        if not toks or toks[0].startswith("(bad)"):
            mn = "(bad)"
        else:
            mn = toks[0]
        if mn in ("call", "jmp") and len(toks) > 1 and re.fullmatch(r"[0-9a-f]+", toks[1]):
            if mn == "call":
                last_call = (addr, int(toks[1], 16))
            else:
                jmps.append((addr, int(toks[1], 16), func))
        if mn in WAIT_FORMS:
            # "fstcw" is fwait + fnstcw: QEMU counts them as two instructions
            insns[addr] = ("fwait", func)
            insns[addr + 1] = ("fn" + mn[1:], func)
        else:
            insns[addr] = (mn, func)
    return insns, calls, jmps


def function_symbols(binary):
    """{name: [addresses]} of the function symbols"""
    out = subprocess.run(["nm", binary], check=True, capture_output=True, text=True).stdout
    f = {}
    for line in out.splitlines():
        p = line.split()
        if len(p) == 3 and p[1] in "TtWw":
            f.setdefault(p[2], []).append(int(p[0], 16))
    return f


def region_args(binary, names, calls, jmps, insns, warn):
    """plugin region= arguments for the named functions that are entered only
    by calls (a tail jump into one would leave it open)"""
    syms = function_symbols(binary)
    args, used = [], []
    for n in names:
        addrs = syms.get(n, [])
        if len(addrs) != 1:
            warn("region %s: %s" % (n, "not in the binary (inlined?)" if not addrs
                                    else "ambiguous symbol"))
            continue
        e = addrs[0]
        rets = sorted({r for (_, t, r) in calls if t == e})
        tail = [j for j in jmps if j[1] == e and j[2] != n]
        if tail:
            warn("region %s: entered by a jump from %s; skipped" % (n, tail[0][2]))
            continue
        if not rets:
            warn("region %s: never called directly; skipped" % n)
            continue
        if len(rets) > 64:
            warn("region %s: too many call sites; skipped" % n)
            continue
        args.append("region=%s@%x@%s" % (n, e, "@".join("%x" % r for r in rets)))
        used.append(n)
    return args, used


def archive_members(paths):
    """{function: member object} for the functions defined in the archives"""
    owner = {}
    for path in paths:
        out = subprocess.run(["nm", "--defined-only", path], check=True, capture_output=True,
                             text=True).stdout
        member = None
        for line in out.splitlines():
            if line.endswith(":") and not line.startswith(" "):
                member = line[:-1].replace(".c.o", "").replace(".o", "")
                continue
            p = line.split()
            if len(p) == 3 and p[1] in "TtWw" and member:
                owner.setdefault(p[2], member)
    return owner


def median_low(xs):
    s = sorted(xs)
    return s[(len(s) - 1) // 2]


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--plugin", required=True, help="libqmb_icount.so")
    ap.add_argument("--qemu", default="qemu-i386")
    ap.add_argument("--cpu", default="pentium2", help="QEMU CPU model (no SSE)")
    ap.add_argument("--cost-table", default=os.path.join(HERE, "geode_cost.tsv"))
    ap.add_argument("--begin", default="qmb_geode_step_begin")
    ap.add_argument("--end", default="qmb_geode_step_end")
    ap.add_argument("--mhz", type=float, default=500.0)
    ap.add_argument("--json", help="write the result as JSON")
    ap.add_argument("--top", type=int, default=15, help="functions in the breakdown")
    ap.add_argument("--skip", type=int, default=0, help="ignore the first N steps")
    ap.add_argument("--quiet", action="store_true")
    ap.add_argument("--region", action="append", default=[],
                    help="report the inclusive cycles of this function per step (repeatable)")
    ap.add_argument("--archive", action="append", default=[],
                    help="group functions by the member of this archive that defines them "
                         "(e.g. libqmb.a: per source file); repeatable")
    ap.add_argument("--alt-cost", action="append", default=[],
                    help="LABEL=PATTERN:CYCLES[;...]: re-weight the counts with these rows first")
    ap.add_argument("--branch-penalty", type=int, default=0,
                    help="cycles charged per conditional branch (all mispredicted)")
    ap.add_argument("--bpred", action="store_true",
                    help="simulate a bimodal branch predictor; mispredictions cost --branch-penalty")
    ap.add_argument("--lines", action="store_true",
                    help="count the distinct 32-byte code and data lines per step")
    ap.add_argument("--miss-cycles", type=int, default=0,
                    help="with --lines: cycles charged per line touched in a step (cold caches)")
    ap.add_argument("workload")
    ap.add_argument("args", nargs=argparse.REMAINDER)
    a = ap.parse_args(argv)

    rows = load_cost_table(a.cost_table)
    try:
        alts = [parse_alt_cost(x) for x in a.alt_cost]
    except ValueError as e:
        ap.error(str(e))
    if a.branch_penalty < 0 or a.miss_cycles < 0:
        ap.error("--branch-penalty and --miss-cycles must be >= 0")
    if a.miss_cycles and not a.lines:
        ap.error("--miss-cycles needs --lines")
    syms = symbols(a.workload, [a.begin, a.end])
    insns, calls, jmps = disassemble(a.workload)
    warnings = []
    reg_args, reg_names = region_args(a.workload, a.region, calls, jmps, insns,
                                      warnings.append)
    classes = sorted({mn for mn, _ in insns.values()})
    cidx = {mn: i for i, mn in enumerate(classes)}
    ccost = [cost_of(rows, mn) for mn in classes]

    with tempfile.TemporaryDirectory(prefix="geode-") as tmp:
        mpath = os.path.join(tmp, "map")
        opath = os.path.join(tmp, "counts")
        with open(mpath, "w") as f:
            for i, mn in enumerate(classes):
                f.write("class %d %d %s\n" % (i, ccost[i], mn))
            for addr in sorted(insns):
                f.write("%x %d\n" % (addr, cidx[insns[addr][0]]))
        plug = "%s,map=%s,begin=0x%x,end=0x%x,out=%s" % (
            os.path.abspath(a.plugin), mpath, syms[a.begin], syms[a.end], opath)
        if reg_args:
            plug += "," + ",".join(reg_args)
        if a.lines:
            plug += ",lines=1"
        if a.bpred:
            plug += ",bpred=1"
        cmd = [a.qemu, "-cpu", a.cpu, "-plugin", plug, a.workload] + a.args
        run = subprocess.run(cmd, capture_output=True, text=True)
        if run.returncode != 0:
            sys.stderr.write(run.stderr)
            raise SystemExit("geode_estimate: workload failed (%d): %s" %
                             (run.returncode, " ".join(cmd)))
        steps, addrs, names, step_regions, step_lines, step_bm = [], [], {}, [], [], []
        with open(opath) as f:
            for line in f:
                p = line.split()
                if p[0] == "step":
                    cls, reg, ln, bm = {}, {}, [0, 0], None
                    for kv in p[6:]:
                        if kv.startswith("BM:"):
                            bm = int(kv[3:])
                            continue
                        if kv.startswith("LI:") or kv.startswith("LD:"):
                            ln[kv[1] == "D"] = int(kv[3:])
                            continue
                        if kv[0] == "R":
                            k, c, n, calls_ = kv[1:].split(":")
                            reg[int(k)] = (int(c), int(n), int(calls_))
                            continue
                        k, v = kv.split(":")
                        cls[int(k)] = int(v)
                    steps.append((int(p[3]), int(p[5]), cls))
                    step_regions.append(reg)
                    step_lines.append(ln)
                    step_bm.append(bm)
                elif p[0] == "addr":
                    addrs.append((int(p[1], 16), int(p[2]), int(p[3]), int(p[4])))
                elif p[0] == "class":
                    names[int(p[1])] = (int(p[2]), p[3])
    if a.skip:
        steps = steps[a.skip:]
        step_regions = step_regions[a.skip:]
        step_lines = step_lines[a.skip:]
        step_bm = step_bm[a.skip:]
    if not steps:
        raise SystemExit("geode_estimate: the workload closed no step")
    unknown = len(classes)  # the plugin's extra class

    # recompute cycles from the class counts (must agree with the plugin)
    per_cycles = []
    for insn, cyc, cls in steps:
        c = sum(n * (ccost[k] if k < unknown else 1) for k, n in cls.items())
        if c != cyc:
            raise SystemExit("geode_estimate: cycle mismatch %d != %d" % (c, cyc))
        per_cycles.append(c)
    per_insn = [s[0] for s in steps]
    nstep = len(steps)
    worst_i = max(range(nstep), key=lambda i: (per_cycles[i], -i))
    hz = a.mhz * 1e6

    # per function: mean over all steps (totals / steps) and the costliest step
    # (the plugin's worst step is over all steps, before --skip)
    func = {}
    unknown_insn = 0
    for addr, k, tot, worst in addrs:
        if addr in insns:
            mn, fn = insns[addr]
            cyc = ccost[cidx[mn]]
        else:
            fn, cyc = "?", 1
            unknown_insn += tot
        e = func.setdefault(fn, [0, 0, 0, 0])
        e[0] += tot
        e[1] += tot * cyc
        e[2] += worst
        e[3] += worst * cyc
    tot_steps = nstep + a.skip
    tot_cyc = sum(e[1] for e in func.values()) or 1
    worst_cyc_all = sum(e[3] for e in func.values()) or 1
    breakdown = []
    for fn, e in sorted(func.items(), key=lambda kv: -kv[1][1]):
        breakdown.append({"function": fn, "instr_mean": e[0] / tot_steps,
                          "cycles_mean": e[1] / tot_steps, "share": e[1] / tot_cyc,
                          "instr_worst": e[2], "cycles_worst": e[3],
                          "share_worst": e[3] / worst_cyc_all})
    # per source module (archive member); the rest is libc / libm / the workload
    modules = []
    if a.archive:
        owner = archive_members(a.archive)
        mod = {}
        for b in breakdown:
            fn = b["function"]
            if fn in owner:
                k = owner[fn]
            elif fn.startswith("__") or fn in ("sqrt", "sin", "cos", "sincos", "atan2", "memset",
                                               "memcpy", "memmove"):
                k = "libc/libm"
            else:
                k = "other"
            e = mod.setdefault(k, [0.0, 0.0, 0, 0])
            e[0] += b["cycles_mean"]
            e[1] += b["instr_mean"]
            e[2] += b["cycles_worst"]
            e[3] += b["instr_worst"]
        modules = [{"module": k, "cycles_mean": v[0], "instr_mean": v[1],
                    "share": v[0] / (tot_cyc / tot_steps), "cycles_worst": v[2],
                    "instr_worst": v[3], "share_worst": v[2] / worst_cyc_all}
                   for k, v in sorted(mod.items(), key=lambda kv: -kv[1][0])]

    # regions: inclusive cycles per step (mean over the steps, and in the worst)
    regions = []
    for i, n in enumerate(reg_names):
        cyc = [sr.get(i, (0, 0, 0))[0] for sr in step_regions]
        ins = [sr.get(i, (0, 0, 0))[1] for sr in step_regions]
        cl = [sr.get(i, (0, 0, 0))[2] for sr in step_regions]
        wr = step_regions[worst_i].get(i, (0, 0, 0))
        regions.append({"region": n, "cycles_mean": sum(cyc) / nstep,
                        "instr_mean": sum(ins) / nstep, "calls_mean": sum(cl) / nstep,
                        "share": sum(cyc) / max(1, sum(per_cycles)),
                        "cycles_worst": wr[0], "instr_worst": wr[1], "calls_worst": wr[2],
                        "share_worst": wr[0] / max(1, per_cycles[worst_i]),
                        "cycles_max": max(cyc) if cyc else 0})

    # per mnemonic class over all steps
    mclass = {}
    for insn, cyc, cls in steps:
        for k, n in cls.items():
            nm = classes[k] if k < unknown else "unknown"
            cc = ccost[k] if k < unknown else 1
            e = mclass.setdefault(nm, [0, 0, cc])
            e[0] += n
            e[1] += n * cc
    mn_break = [{"mnemonic": k, "cost": v[2], "instr_mean": v[0] / nstep,
                 "cycles_mean": v[1] / nstep, "share": v[1] / max(1, sum(per_cycles))}
                for k, v in sorted(mclass.items(), key=lambda kv: -kv[1][1])]

    # what the table ignores: other latencies, mispredictions, cold caches
    def ms(c):
        return c / hz * 1e3

    def summary(cyc):
        w = max(range(nstep), key=lambda i: (cyc[i], -i))
        return {"cycles_median": median_low(cyc), "cycles_worst": cyc[w], "worst_step": w + a.skip,
                "geode_ms_median": ms(median_low(cyc)), "geode_ms_worst": ms(cyc[w])}

    alt_res = {}
    for label, extra in alts:
        acost = [cost_of(extra + rows, mn) for mn in classes]
        cyc = [sum(n * (acost[k] if k < unknown else 1) for k, n in cls.items())
               for _, _, cls in steps]
        alt_res[label] = dict(summary(cyc), rows={r[2]: r[1] for r in extra})
    cond = {k for k, mn in enumerate(classes) if COND_BRANCH.match(mn)}
    nbr = [sum(n for k, n in cls.items() if k in cond) for _, _, cls in steps]
    extra_cyc = [a.branch_penalty * b for b in nbr]
    branches = dict(summary([c + e for c, e in zip(per_cycles, extra_cyc)]),
                    penalty=a.branch_penalty, cond_branches_median=median_low(nbr),
                    cond_branches_max=max(nbr), cond_branches_worst_step=nbr[worst_i])
    bpred = None
    if a.bpred:
        if any(b is None for b in step_bm):
            raise SystemExit("geode_estimate: the plugin reported no branch predictions")
        bpred = dict(summary([c + a.branch_penalty * b for c, b in zip(per_cycles, step_bm)]),
                     penalty=a.branch_penalty, mispredicted_median=median_low(step_bm),
                     mispredicted_max=max(step_bm), mispredicted_worst_step=step_bm[worst_i],
                     rate_worst_step=step_bm[worst_i] / max(1, nbr[worst_i]))
    lines = None
    if a.lines:
        if len(step_lines) != nstep:
            raise SystemExit("geode_estimate: the plugin reported no lines")
        nl = [li + ld for li, ld in step_lines]
        cold = [c + a.miss_cycles * n for c, n in zip(per_cycles, nl)]
        lines = dict(summary(cold), miss_cycles=a.miss_cycles, line_bytes=32,
                     ilines_max=max(li for li, _ in step_lines),
                     dlines_max=max(ld for _, ld in step_lines),
                     lines_median=median_low(nl), lines_max=max(nl),
                     ilines_worst_step=step_lines[worst_i][0],
                     dlines_worst_step=step_lines[worst_i][1])
        extra_cyc = [e + a.miss_cycles * n for e, n in zip(extra_cyc, nl)]
    # everything ignored at once: the sum of the bounds above, per step
    pessimistic = summary([c + e for c, e in zip(per_cycles, extra_cyc)])

    workload = {}
    for line in run.stdout.splitlines():
        p = line.split()
        if len(p) == 2:
            try:
                workload[p[0]] = int(p[1])
            except ValueError:
                try:
                    workload[p[0]] = float(p[1])
                except ValueError:
                    workload[p[0]] = p[1]

    res = {
        "workload": os.path.basename(a.workload), "counter": "qemu-i386 TCG plugin qmb_icount",
        "cost_table": os.path.basename(a.cost_table), "mhz": a.mhz, "steps": nstep,
        "instr_median": median_low(per_insn), "instr_worst": max(per_insn),
        "cycles_median": median_low(per_cycles), "cycles_worst": per_cycles[worst_i],
        "worst_step": worst_i + a.skip,
        "geode_ms_median": median_low(per_cycles) / hz * 1e3,
        "geode_ms_worst": per_cycles[worst_i] / hz * 1e3,
        "unknown_instr": unknown_insn,
        "per_step_cycles": per_cycles, "per_step_instr": per_insn,
        "per_step_mispredicted": step_bm if a.bpred else None,
        "per_step_lines": step_lines if a.lines else None,
        "functions": breakdown[:max(a.top, 0) or None], "mnemonics": mn_break[:40],
        "modules": modules, "regions": regions, "warnings": warnings,
        "alt_costs": alt_res, "branches": branches, "bpred": bpred, "lines": lines,
        "pessimistic": pessimistic,
        "workload_out": workload,
    }
    if a.json:
        with open(a.json, "w") as f:
            json.dump(res, f, indent=1)
    if not a.quiet:
        print("Geode LX estimate of %s: %d steps (counter: QEMU plugin; cost table %s; %.0f MHz)"
              % (res["workload"], nstep, res["cost_table"], a.mhz))
        print("  instructions/step  median %10d   worst %10d" % (res["instr_median"],
                                                                res["instr_worst"]))
        print("  cycles/step        median %10d   worst %10d  (step %d)" % (
            res["cycles_median"], res["cycles_worst"], res["worst_step"]))
        print("  ms/step            median %10.3f   worst %10.3f" % (res["geode_ms_median"],
                                                                res["geode_ms_worst"]))
        print("  where the cycles go (mean step | worst step):")
        for b in breakdown[:a.top]:
            print("    %-34s %5.1f%% %9.0f cyc | %5.1f%% %9d cyc" % (
                b["function"][:34], 100 * b["share"], b["cycles_mean"], 100 * b["share_worst"],
                b["cycles_worst"]))
        if regions:
            print("  by stage, inclusive (mean step | worst step) [calls per step]:")
            for b in regions:
                print("    %-34s %5.1f%% %9.0f cyc | %5.1f%% %9d cyc  [%.2f]" % (
                    b["region"][:34], 100 * b["share"], b["cycles_mean"], 100 * b["share_worst"],
                    b["cycles_worst"], b["calls_mean"]))
        for w in warnings:
            print("  note: " + w)
        if modules:
            print("  by module (mean step | worst step):")
            for b in modules:
                print("    %-34s %5.1f%% %9.0f cyc | %5.1f%% %9d cyc" % (
                    b["module"][:34], 100 * b["share"], b["cycles_mean"], 100 * b["share_worst"],
                    b["cycles_worst"]))
        print("  by mnemonic (mean step):")
        for b in mn_break[:12]:
            print("    %-10s x%-4d %9.0f instr %9.0f cyc %5.1f%%" % (
                b["mnemonic"], b["cost"], b["instr_mean"], b["cycles_mean"], 100 * b["share"]))
        for label, r in alt_res.items():
            print("  re-weighted %-12s median %8.3f ms  worst %8.3f ms  (%s)" % (
                label, r["geode_ms_median"], r["geode_ms_worst"],
                ", ".join("%s %d" % kv for kv in r["rows"].items())))
        if a.branch_penalty:
            print("  all %d..%d conditional branches mispredicted (+%d cyc): worst %.3f ms" % (
                min(nbr), max(nbr), a.branch_penalty, branches["geode_ms_worst"]))
        if bpred:
            print("  bimodal predictor: %d..%d mispredicted/step (+%d cyc): worst %.3f ms" % (
                min(step_bm), max(step_bm), a.branch_penalty, bpred["geode_ms_worst"]))
        if lines:
            print("  cold caches: %d..%d lines/step (code <= %d, data <= %d) x %d cyc: "
                  "worst %.3f ms" % (min(nl), max(nl), lines["ilines_max"], lines["dlines_max"],
                                     a.miss_cycles, lines["geode_ms_worst"]))
        if a.branch_penalty or lines:
            print("  all of these at once: worst %.3f ms" % pessimistic["geode_ms_worst"])
        if unknown_insn:
            print("  warning: %d executed instructions outside the disassembly" % unknown_insn)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
