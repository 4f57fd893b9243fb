#!/usr/bin/python3
"""qmb-bench - replay a recorded walk through qmb_step for the NAO models.

For each model (nao: torso + legs, the default; nao_full: torso, head, arms,
legs; baseline: the torso-only "classic UKF") it reports
  - host wall-clock ns per step: median, p99, max (each the best over --reps
    repetitions of the whole walk; host build, native),
  - the Geode LX 800 estimate per step: median and worst (ms at 500 MHz) and
    the executed instructions (i586/x87 static build under qemu-i386 with the
    qmb_icount plugin, weighted by tools/geode/geode_cost.tsv: an estimate,
    QEMU is the counter),
  - sizeof(qmb_data) and the deepest stack use of qmb_step, both of the Geode
    (32-bit) build when it is there (else of the host build); the stack is
    measured by running the replay on a painted stack;
  - what the Geode estimate ignores, bounded (tools/geode/README.md):
    geode_ms_bound, the worst step when every step runs all opt.max_iter
    position iterations (a second replay with --forced); geode_ms_bound_slip,
    the same with a loaded foot read as slipped in every step (the
    projections' slip path on every step, --forced-slip); geode_ms_range,
    the worst step re-weighted with x87 add/multiply at 3/4 and at 6/11
    cycles; geode_ms_worst_cold, every 32-byte line a step touches charged
    one miss to DDR (MISS_CYCLES); geode_ms_worst_branch, every conditional
    branch mispredicted (BRANCH_PENALTY); geode_ms_worst_bpred, the
    mispredictions of a simulated bimodal predictor (an estimate);
  - the host step time as a ratio to the leg odometry (tools/legodo, timed
    in the same replay) and to the one-body UKF (model baseline).

  qmb-bench [--models nao,nao_full,baseline] [--walk FILE | --synthetic SECONDS]
            [--reps N] [--no-host] [--no-geode] [--no-forced] [--json FILE]
            [--details FILE] [--check-models LIST] [--check-geode-worst-ms MS]
            [--check-host-median-ns NS] [--check-data-bytes B]
            [--check-stack-bytes B] [--check KEY=LIMIT ...]

--json writes {"models": {NAME: {KEY: value}}} with the keys of KEYS below; a
figure that was not measured is null. The --check-* options turn the run
into a test: exit status 1 if a figure of a model in --check-models
(default: nao) is above its limit (--check KEY=LIMIT for any key;
geode_ms_range checks its high end).
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

MODELS = ("nao", "nao_full", "baseline")
# stages of qmb_step whose inclusive Geode cycles are reported (functions of
# the library; names not in the binary, e.g. inlined, are skipped)
REGIONS = ("qmb_ukf_predict", "qmb_ukf_update_gyro", "qmb_ukf_update_posfix", "qmb_contact_update",
           "qmb_kin_update", "qmb_com_update", "qmb_project_pos", "qmb_project_vel",
           "qmb_constraint_pos", "qmb_constraint_vel", "qmb_prj_solve", "qmb_prj_cov_update_bodies",
           "qmb_prj_cov_update_common", "qmb_cm_predict", "qmb_cm_update", "qmb_la_chol_env",
           "qmb_la_chol", "qmb_la_chol_solve_env", "qmb_la_fwd_subst_env")
KEYS = ("geode_ms_median", "geode_ms_worst", "geode_ms_bound", "geode_ms_bound_slip",
        "geode_ms_worst_cold",
        "geode_ms_range", "geode_ms_worst_branch", "geode_ms_worst_bpred",
        "geode_ms_worst_pessimistic",
        "instr_median", "instr_worst", "instr_bound", "host_ns_median", "host_ns_p99",
        "host_ns_max", "legodo_ns_median", "host_ratio_legodo", "host_ratio_ukf",
        "data_bytes", "stack_bytes")
# what the cost table ignores (tools/geode/README.md, "What the estimate ignores")
FP_ADD = r"fi?(add|sub|subr)[slp]?"  # the rows of geode_cost.tsv for x87 add and multiply
FP_MUL = r"fi?mul[slp]?"
FP_RANGE = (("fp_3_4", 3, 4), ("fp_6_11", 6, 11))  # add/mul cycles: low, high
MISS_CYCLES = 60  # one 32-byte line from DDR: 25 cycles + 70 ns (7-cpu.com, Geode LX 800)
BRANCH_PENALTY = 8  # cycles per mispredicted branch (7-cpu.com; 5-8 wiki.laptop.org)


def kv(text):
    out = {}
    for line in text.splitlines():
        p = line.split()
        if len(p) != 2:
            continue
        try:
            out[p[0]] = int(p[1])
        except ValueError:
            try:
                out[p[0]] = float(p[1])
            except ValueError:
                out[p[0]] = p[1]
    return out


def runner_for(cfg, model, geode):
    key = ("geode_" if geode else "host_") + ("run_full" if model == "nao_full" else "run")
    return cfg.get(key) or None


def walk_args(a):
    if a.synthetic:
        return ["--synthetic", str(a.synthetic)]
    return ["--walk", a.walk]


def geode_estimate(cfg, a, m, geode, forced=None):
    """the estimator's JSON for one replay of model m under QEMU (forced:
    None, "--forced" or "--forced-slip", options of the replay program)"""
    with tempfile.TemporaryDirectory(prefix="qmb-bench-") as tmp:
        js = os.path.join(tmp, "est.json")
        cmd = [sys.executable, cfg["geode_estimate"], "--plugin", cfg["plugin"],
               "--cost-table", cfg["cost_table"], "--json", js, "--quiet",
               "--top", str(a.top), "--lines", "--miss-cycles", str(MISS_CYCLES),
               "--branch-penalty", str(BRANCH_PENALTY), "--bpred"]
        for label, add, mul in FP_RANGE:
            cmd += ["--alt-cost", "%s=%s:%d;%s:%d" % (label, FP_ADD, add, FP_MUL, mul)]
        lib = cfg.get("geode_lib_full" if m == "nao_full" else "geode_lib")
        if lib and os.path.exists(lib) and not forced:
            cmd += ["--archive", lib]
        for rg in REGIONS if not forced else ():
            cmd += ["--region", rg]
        cmd += [geode, m] + walk_args(a) + ["--no-timing"] + ([forced] if forced else [])
        p = subprocess.run(cmd, capture_output=True, text=True)
        if p.returncode != 0:
            sys.stderr.write(p.stdout + p.stderr)
            raise SystemExit("qmb-bench: Geode estimate of %s %s failed" % (m, forced or ""))
        with open(js) as f:
            g = json.load(f)
    for k in ("per_step_cycles", "per_step_instr", "per_step_mispredicted", "per_step_lines"):
        g.pop(k, None)
    return g


def host_replay(cfg, a, m, legodo):
    host = runner_for(cfg, m, False)
    if not host or not os.path.exists(host):
        raise SystemExit("qmb-bench: no host replay program for %s" % m)
    p = subprocess.run([host, m] + walk_args(a) + ["--reps", str(a.reps)]
                       + (["--legodo"] if legodo else []), capture_output=True, text=True)
    if p.returncode != 0:
        sys.stderr.write(p.stdout + p.stderr)
        raise SystemExit("qmb-bench: host replay of %s failed" % m)
    return kv(p.stdout)


def ratio(x, y):
    return x / y if x is not None and y else None


def main(argv):
    ap = argparse.ArgumentParser(prog="qmb-bench", description=__doc__.splitlines()[0])
    ap.add_argument("--config", required=True, help=argparse.SUPPRESS)
    ap.add_argument("--models", default=",".join(MODELS))
    ap.add_argument("--walk", help="walk file (default: the recorded walk of tests/data)")
    ap.add_argument("--synthetic", type=float, help="use a synthetic walk of this many seconds")
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--no-host", action="store_true")
    ap.add_argument("--no-geode", action="store_true")
    ap.add_argument("--no-forced", action="store_true",
                    help="skip the forced replays (no geode_ms_bound, geode_ms_bound_slip)")
    ap.add_argument("--json")
    ap.add_argument("--details", help="write everything measured (incl. per-function cycles)")
    ap.add_argument("--top", type=int, default=12)
    ap.add_argument("--quiet", action="store_true")
    ap.add_argument("--check-models", default="nao")
    ap.add_argument("--check-geode-worst-ms", type=float)
    ap.add_argument("--check-host-median-ns", type=float)
    ap.add_argument("--check-data-bytes", type=int)
    ap.add_argument("--check-stack-bytes", type=int)
    ap.add_argument("--check", action="append", default=[], metavar="KEY=LIMIT",
                    help="fail if KEY (any --json key) is above LIMIT; repeatable")
    a = ap.parse_args(argv)
    extra_checks = []
    for c in a.check:
        k, eq, lim = c.partition("=")
        try:
            lim = float(lim)
        except ValueError:
            lim = float("nan")
        if not eq or k not in KEYS or lim != lim or lim in (float("inf"), float("-inf")):
            ap.error("bad --check %r (KEY=LIMIT, KEY one of %s)" % (c, ", ".join(KEYS)))
        extra_checks.append((k, lim))
    with open(a.config) as f:
        cfg = json.load(f)
    if not a.walk and not a.synthetic:
        a.walk = cfg.get("walk")
        if not a.walk or not os.path.exists(a.walk):
            sys.stderr.write("qmb-bench: no recorded walk (%s): synthetic walk of 4 s\n" % a.walk)
            a.synthetic = 4.0
    models = [m for m in a.models.split(",") if m]
    for m in models:
        if m not in MODELS:
            raise SystemExit("qmb-bench: unknown model %s" % m)

    results, details = {}, {}
    for m in models:
        r = {k: None for k in KEYS}
        d = {}
        if not a.no_host:
            h = host_replay(cfg, a, m, legodo=True)
            d["host"] = h
            for k in ("host_ns_median", "host_ns_p99", "host_ns_max", "legodo_ns_median",
                      "data_bytes", "stack_bytes"):
                r[k] = h.get(k)
            r["host_ratio_legodo"] = ratio(r["host_ns_median"], r["legodo_ns_median"])
        geode = runner_for(cfg, m, True)
        if not a.no_geode:
            if not geode or not os.path.exists(geode):
                raise SystemExit("qmb-bench: no Geode replay program for %s "
                                 "(configure with the Geode sub-build)" % m)
            g = geode_estimate(cfg, a, m, geode)
            d["geode"] = g
            for k in ("geode_ms_median", "geode_ms_worst", "instr_median", "instr_worst"):
                r[k] = g[k]
            r["geode_ms_range"] = [g["alt_costs"][lb]["geode_ms_worst"] for lb, _, _ in FP_RANGE]
            r["geode_ms_worst_cold"] = g["lines"]["geode_ms_worst"]
            r["geode_ms_worst_branch"] = g["branches"]["geode_ms_worst"]
            r["geode_ms_worst_bpred"] = g["bpred"]["geode_ms_worst"]
            r["geode_ms_worst_pessimistic"] = g["pessimistic"]["geode_ms_worst"]
            if not a.no_forced:
                # the forced replays follow their own trajectories: a bound
                # is the larger of their worst step and the plain replay's
                for opt, key in (("--forced", "geode_ms_bound"),
                                 ("--forced-slip", "geode_ms_bound_slip")):
                    f = geode_estimate(cfg, a, m, geode, opt)
                    fw = f.get("workload_out", {})
                    if fw.get("steps_below_max_iter", 1) != 0:
                        raise SystemExit("qmb-bench: %s replay of %s: %s steps stopped before "
                                         "max_iter" % (opt, m, fw.get("steps_below_max_iter")))
                    d["geode" + opt.replace("--", "_").replace("-", "_")] = f
                    r[key] = max(f["geode_ms_worst"], g["geode_ms_worst"])
                    if opt == "--forced":
                        r["instr_bound"] = max(f["instr_worst"], g["instr_worst"])
            w = g.get("workload_out", {})
            r["data_bytes"] = w.get("data_bytes", r["data_bytes"])
            r["stack_bytes"] = w.get("stack_bytes", r["stack_bytes"])
            # the static figure from -fstack-usage along the call graph
            sud = cfg.get("geode_su_full" if m == "nao_full" else "geode_su")
            lib = cfg.get("geode_lib_full" if m == "nao_full" else "geode_lib")
            if cfg.get("stack_usage") and sud and lib and os.path.isdir(sud) and os.path.exists(lib):
                with tempfile.TemporaryDirectory(prefix="qmb-bench-") as tmp:
                    js = os.path.join(tmp, "su.json")
                    p = subprocess.run([sys.executable, cfg["stack_usage"], "--su-dir", sud,
                                        "--archive", lib, "--json", js],
                                       capture_output=True, text=True)
                    if p.returncode == 0:
                        with open(js) as f:
                            d["stack_static"] = json.load(f)
        results[m] = r
        details[m] = d

    # the one-body UKF's host time (run it when it is not among the models)
    if not a.no_host:
        ukf = results["baseline"]["host_ns_median"] if "baseline" in results else \
            host_replay(cfg, a, "baseline", legodo=False).get("host_ns_median")
        for m, r in results.items():
            r["host_ratio_ukf"] = ratio(r["host_ns_median"], ukf)

    if a.json:
        with open(a.json, "w") as f:
            json.dump({"models": results}, f, indent=1)
            f.write("\n")
    if a.details:
        with open(a.details, "w") as f:
            json.dump({"models": results, "details": details,
                       "walk": a.walk if not a.synthetic else "synthetic %gs" % a.synthetic},
                      f, indent=1)
            f.write("\n")

    def fmt(v, scale=1.0, spec="%.0f"):
        return "-" if v is None else spec % (v * scale)

    if not a.quiet:
        src = a.walk if not a.synthetic else "synthetic walk, %g s" % a.synthetic
        anyd = next(iter(details.values()), {})
        w = anyd.get("geode", {}).get("workload_out") or anyd.get("host", {})
        print("qmb-bench: %s; %s steps (%s single / %s double support samples); models: %s"
              % (src, w.get("steps", "?"), w.get("walk_single_support", "?"),
                 w.get("walk_double_support", "?"), w.get("model_source", "?")))
        print("%-9s %9s %9s %10s %10s %9s %9s %9s %10s %8s" % (
            "model", "geode_ms", "geode_ms", "instr", "instr", "host_us", "host_us", "host_us",
            "qmb_data", "stack"))
        print("%-9s %9s %9s %10s %10s %9s %9s %9s %10s %8s" % (
            "", "median", "worst", "median", "worst", "median", "p99", "max", "bytes", "bytes"))
        for m, r in results.items():
            print("%-9s %9s %9s %10s %10s %9s %9s %9s %10s %8s" % (
                m, fmt(r["geode_ms_median"], spec="%.3f"), fmt(r["geode_ms_worst"], spec="%.3f"),
                fmt(r["instr_median"]), fmt(r["instr_worst"]),
                fmt(r["host_ns_median"], 1e-3, "%.1f"), fmt(r["host_ns_p99"], 1e-3, "%.1f"),
                fmt(r["host_ns_max"], 1e-3, "%.1f"), fmt(r["data_bytes"]),
                fmt(r["stack_bytes"])))
        print("\nwhat the estimate ignores, bounded (worst step, ms; README of tools/geode):")
        print("%-9s %9s %9s %15s %9s %9s %9s %9s | host ratio to %6s %6s" % (
            "model", "forced", "+slip", "fp 3/4..6/11", "cold", "branches", "bimodal", "all",
            "legodo", "ukf"))
        for m, r in results.items():
            rg = r["geode_ms_range"]
            print("%-9s %9s %9s %15s %9s %9s %9s %9s | %20s %6s" % (
                m, fmt(r["geode_ms_bound"], spec="%.3f"),
                fmt(r["geode_ms_bound_slip"], spec="%.3f"),
                "-" if rg is None else "%.3f..%.3f" % tuple(rg),
                fmt(r["geode_ms_worst_cold"], spec="%.3f"),
                fmt(r["geode_ms_worst_branch"], spec="%.3f"),
                fmt(r["geode_ms_worst_bpred"], spec="%.3f"),
                fmt(r["geode_ms_worst_pessimistic"], spec="%.3f"),
                fmt(r["host_ratio_legodo"], spec="%.2f"), fmt(r["host_ratio_ukf"], spec="%.2f")))
        for m, d in details.items():
            g = d.get("geode")
            if not g:
                continue
            st = d.get("stack_static")
            if st:
                print("\n%s: stack %s bytes measured (painted, 32-bit, libm included); "
                      "%d bytes by -fstack-usage along %s" % (
                          m, results[m]["stack_bytes"], st["stack_bytes"],
                          " > ".join(st["path"])))
            print("%s: where the Geode cycles go (mean step | worst step %d)" % (
                m, g["worst_step"]))
            for b in g.get("regions", []):
                if b["calls_mean"] > 0:
                    print("  %-36s %5.1f%% %9.0f cyc | %5.1f%% %9d cyc  (%.2f calls)" % (
                        b["region"][:36] + "()", 100 * b["share"], b["cycles_mean"],
                        100 * b["share_worst"], b["cycles_worst"], b["calls_mean"]))
            for b in g.get("modules", []):
                print("  %-36s %5.1f%% %9.0f cyc | %5.1f%% %9d cyc" % (
                    "[" + b["module"][:34] + "]", 100 * b["share"], b["cycles_mean"],
                    100 * b["share_worst"], b["cycles_worst"]))
            for b in g["functions"][:a.top]:
                print("  %-36s %5.1f%% %9.0f cyc | %5.1f%% %9d cyc" % (
                    b["function"][:36], 100 * b["share"], b["cycles_mean"],
                    100 * b["share_worst"], b["cycles_worst"]))

    fails = []
    checks = [("geode_ms_worst", a.check_geode_worst_ms), ("host_ns_median", a.check_host_median_ns),
              ("data_bytes", a.check_data_bytes), ("stack_bytes", a.check_stack_bytes)]
    checks += extra_checks
    for m in [x for x in a.check_models.split(",") if x]:
        if m not in results:
            fails.append("%s not measured (not in --models)" % m)
            continue
        for k, lim in checks:
            if lim is None:
                continue
            v = results[m][k]
            if isinstance(v, list):
                v = v[-1]  # a range: its high end
            if v is None:
                fails.append("%s %s not measured" % (m, k))
            elif v > lim:
                fails.append("%s %s = %g > %g" % (m, k, v, lim))
            elif not a.quiet:
                print("check %s %s = %g <= %g: ok" % (m, k, v, lim))
    for f in fails:
        print("FAIL: " + f)
    return 1 if fails else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
