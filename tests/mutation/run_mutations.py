#!/usr/bin/python3
"""Mutation testing of the qmb library (src/).

Each mutation in mutations.tsv replaces one exact snippet of one file of
src/ (the snippet must occur exactly once). For each mutant this script

  1. copies the source tree once into WORK/src-copy (only files that changed
     are rewritten, so the scratch build stays incremental) and configures a
     persistent scratch build WORK/build with the host tools;
  2. writes the mutated file into the copy, rebuilds the targets the tests
     need, runs the test stages (below) and puts the original file back;
  3. records the outcome: killed (a test failed; the first stage that failed
     names the killing tests), survived, build-error (the mutant does not
     compile or a build step rejects it), timeout (a stage ran over its
     limit: counted as killed, since the tests noticed).

The worktree's own src/ is never written. Results: WORK/results-LIST.json
and WORK/results-LIST.md (LIST: full, short or only): one row per mutant,
and the score: killed or timed out over the mutants that built, those
listed as equivalent left out. Exit status 1 if a
mutant marked `kill` in the list survived (or did not build: a mutation that
no longer compiles must be fixed in the list), 2 on usage errors. Mutants
marked `open` (a known gap of the tests, README.md) may survive.

Test stages (the first failing stage stops the mutant, unless --all-stages):
  unit         ctest -L unit -LE float (the Check suites) and the fuzz_corpus_*
               replays (the fuzz harnesses' contract on their seeds; not the
               fuzz_known_* tests, which expect the library's open violations)
  integration  the fast end-to-end checks: mutation_walk_targets,
               mutation_fall_targets, mutation_collision_targets (replays of
               recorded simulator runs through the estimator node with the
               README's figures as bounds, tests/mutation/replay_targets.py),
               hil_estimator_gaps, hil_estimator_hostile
"""
import argparse
import csv
import json
import os
import shutil
import signal
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))

STAGES = [
    ("unit", ["-L", "^(unit|fuzz_corpus)$", "-LE", "float", "-E", "^fuzz_known_"]),
    ("integration", ["-R", "^(mutation_walk_targets|mutation_fall_targets|"
                     "mutation_collision_targets|hil_estimator_gaps|hil_estimator_hostile)$"]),
]

# what the stages run (built explicitly: the whole tree would rebuild the
# Geode, fuzzing and sanitizer sub-builds for every mutant)
TARGETS = [
    "test_la", "test_quat", "test_kin", "test_model", "test_ukf", "test_common",
    "test_constraint", "test_project", "test_contact", "test_step", "test_legodo",
    "test_est_seq", "fuzz_step_replay", "fuzz_reset_replay", "fuzz_model_replay",
    "fuzz_lcm_replay", "qmb-sim", "qmb-estimator", "qmb-eval", "hil_log_mangle",
    "hil_hostile_log",
]
# extra targets of tests added under tests/unit or tests/mutation (built if
# the configured tree has them)
OPTIONAL_TARGETS = ["test_outputs"]

STAGE_TIMEOUT = {"unit": 300, "integration": 600}
BUILD_TIMEOUT = 900


def log(msg):
    print(msg, flush=True)


def read_mutations(path):
    """mutations.tsv: id, file, original, replacement, lists, expect, breaks
    (tab-separated; a literal \\n in a snippet is a newline, \\t a tab)."""
    muts = []
    with open(path, newline="") as f:
        for n, row in enumerate(csv.reader(f, delimiter="\t", quoting=csv.QUOTE_NONE), 1):
            if not row or row[0].startswith("#"):
                continue
            if len(row) != 7:
                raise SystemExit(f"{path}:{n}: {len(row)} fields, want 7")
            mid, file, orig, repl, lists, expect, breaks = row
            unesc = lambda s: s.replace("\\n", "\n").replace("\\t", "\t")
            if expect not in ("kill", "equivalent", "open"):
                raise SystemExit(f"{path}:{n}: expect must be kill, equivalent or open, not {expect}")
            muts.append({"id": mid, "file": file, "orig": unesc(orig), "repl": unesc(repl),
                         "lists": lists.split(","), "expect": expect, "breaks": breaks})
    ids = [m["id"] for m in muts]
    dup = {i for i in ids if ids.count(i) > 1}
    if dup:
        raise SystemExit(f"{path}: duplicate ids {sorted(dup)}")
    return muts


def check_mutations(muts, root):
    """every snippet occurs exactly once in its file of root"""
    bad = []
    for m in muts:
        p = os.path.join(root, m["file"])
        if not m["file"].startswith("src/") or not os.path.isfile(p):
            bad.append(f"{m['id']}: {m['file']} is not a file of src/")
            continue
        n = open(p).read().count(m["orig"])
        if n != 1:
            bad.append(f"{m['id']}: the original snippet occurs {n} times in {m['file']}")
        if m["orig"] == m["repl"]:
            bad.append(f"{m['id']}: replacement equals the original")
    return bad


def source_files(root):
    out = subprocess.run(["git", "-C", root, "ls-files", "-co", "--exclude-standard"],
                         check=True, capture_output=True, text=True).stdout.split("\n")
    return [f for f in out if f and not f.startswith("build") and os.path.isfile(os.path.join(root, f))]


def sync_copy(root, copy):
    """copy the tree's source files into copy; rewrite only changed files"""
    n = 0
    for f in source_files(root):
        src, dst = os.path.join(root, f), os.path.join(copy, f)
        with open(src, "rb") as a:
            data = a.read()
        if os.path.isfile(dst):
            with open(dst, "rb") as b:
                if b.read() == data:
                    continue
        os.makedirs(os.path.dirname(dst), exist_ok=True)
        # a new mtime (not the tree's): the scratch build's objects may be
        # newer than the tree's file (built from a mutant restored later)
        shutil.copyfile(src, dst)
        shutil.copymode(src, dst)
        n += 1
    return n


def run(cmd, timeout, cwd=None, env=None):
    """run cmd in its own process group; (returncode or 'timeout', output)"""
    p = subprocess.Popen(cmd, cwd=cwd, env=env, stdout=subprocess.PIPE,
                         stderr=subprocess.STDOUT, text=True, start_new_session=True)
    try:
        out, _ = p.communicate(timeout=timeout)
        return p.returncode, out
    except subprocess.TimeoutExpired:
        os.killpg(p.pid, signal.SIGKILL)
        out, _ = p.communicate()
        return "timeout", out


def configure(copy, build, jobs):
    os.makedirs(build, exist_ok=True)
    if not os.path.isfile(os.path.join(build, "CMakeCache.txt")):
        log(f"configuring the scratch build {build}")
    rc, out = run(["cmake", "-S", copy, "-B", build, "-DCMAKE_BUILD_TYPE=RelWithDebInfo",
                   "-DQMB_BUILD_TOOLS=ON", "-DQMB_GEODE_BUILD=OFF", "-DQMB_ASAN_TESTS=OFF"],
                  BUILD_TIMEOUT)
    if rc != 0:
        sys.stderr.write(out)
        raise SystemExit("run_mutations: configuring the scratch build failed")


def build_targets(build):
    """the targets the stages need that this tree defines"""
    help_out = subprocess.run(["cmake", "--build", build, "--target", "help"],
                              capture_output=True, text=True).stdout
    have = {line.split()[-1] for line in help_out.splitlines() if line.startswith("... ")}
    missing = [t for t in TARGETS if t not in have]
    if missing:
        raise SystemExit(f"run_mutations: the scratch build has no target {missing}")
    return TARGETS + [t for t in OPTIONAL_TARGETS if t in have]


def build(build_dir, targets, jobs):
    env = dict(os.environ)
    env.pop("MAKEFLAGS", None)
    return run(["cmake", "--build", build_dir, "-j", str(jobs), "--target"] + targets,
               BUILD_TIMEOUT, env=env)


def failed_tests(out):
    """names of the failed tests from ctest's summary"""
    names = []
    grab = False
    for line in out.splitlines():
        if "The following tests FAILED" in line:
            grab = True
            continue
        if grab:
            parts = line.split()
            if len(parts) >= 3 and parts[1] == "-":
                names.append(parts[2])
    return names


def run_stages(build_dir, jobs, all_stages):
    """(outcome, killing tests, stage, seconds per stage)"""
    times, outcome, killers, stage_hit = {}, "survived", [], ""
    for name, sel in STAGES:
        t0 = time.time()
        env = dict(os.environ)
        env.pop("MAKEFLAGS", None)
        rc, out = run(["ctest", "--test-dir", build_dir, "-j", str(jobs), "--timeout", "300"] + sel,
                      STAGE_TIMEOUT[name], env=env)
        times[name] = round(time.time() - t0, 1)
        if "No tests were found" in out:
            raise SystemExit(f"run_mutations: stage {name} selects no test")
        if rc == "timeout":
            if outcome == "survived":
                outcome, killers, stage_hit = "timeout", [f"(stage {name} over {STAGE_TIMEOUT[name]} s)"], name
        elif rc != 0:
            if outcome == "survived":
                outcome, killers, stage_hit = "killed", failed_tests(out) or ["(ctest failed)"], name
            else:
                killers += [t for t in failed_tests(out) if t not in killers]
        if outcome != "survived" and not all_stages:
            break
    return outcome, killers, stage_hit, times


def apply(copy, m):
    p = os.path.join(copy, m["file"])
    text = open(p).read()
    if text.count(m["orig"]) != 1:
        raise SystemExit(f"run_mutations: {m['id']}: snippet not found once in the copy")
    with open(p, "w") as f:
        f.write(text.replace(m["orig"], m["repl"]))
    return text


def restore(copy, m, text):
    p = os.path.join(copy, m["file"])
    with open(p, "w") as f:
        f.write(text)
    # a new mtime so that make rebuilds the original
    now = time.time()
    os.utime(p, (now, now))


def write_results(work, results, listname, elapsed):
    counted = [r for r in results if r["expect"] != "equivalent"]
    det = [r for r in counted if r["outcome"] in ("killed", "timeout")]
    scored = [r for r in counted if r["outcome"] in ("killed", "timeout", "survived")]
    summary = {
        "list": listname,
        "mutants": len(results),
        "killed": sum(r["outcome"] == "killed" for r in results),
        "timeout": sum(r["outcome"] == "timeout" for r in results),
        "survived": sum(r["outcome"] == "survived" for r in results),
        "build_error": sum(r["outcome"] == "build-error" for r in results),
        "equivalent_listed": sum(r["expect"] == "equivalent" for r in results),
        "open_listed": sum(r["expect"] == "open" for r in results),
        "score": f"{len(det)}/{len(scored)}",
        "seconds": round(elapsed, 1),
    }
    with open(os.path.join(work, f"results-{listname}.json"), "w") as f:
        json.dump({"summary": summary, "mutants": results}, f, indent=1)
    lines = [f"# Mutation run ({listname} list)", "",
             f"score (killed or timed out / mutants not listed as equivalent that built): **{summary['score']}**; "
             f"{summary['killed']} killed, {summary['timeout']} timeout, {summary['survived']} survived, "
             f"{summary['build_error']} build errors, {summary['equivalent_listed']} listed as equivalent; "
             f"{summary['seconds']:.0f} s", "",
             "| id | file | expect | outcome | stage | killing tests | build s | test s |",
             "|---|---|---|---|---|---|---|---|"]
    for r in results:
        lines.append(f"| {r['id']} | {r['file']} | {r['expect']} | {r['outcome']} | {r['stage']} | "
                     f"{', '.join(r['killers'])} | {r['build_s']} | {sum(r['test_s'].values()):.1f} |")
    with open(os.path.join(work, f"results-{listname}.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    return summary


def main():
    ap = argparse.ArgumentParser(description="mutation testing of src/ (see the module text)")
    ap.add_argument("--list", choices=["short", "full"], default="full",
                    help="which mutants: the short list (must all be killed) or all")
    ap.add_argument("--only", action="append", default=[], metavar="ID",
                    help="run only this mutant (repeatable)")
    ap.add_argument("--jobs", type=int, default=2, help="parallel build and test jobs (default 2)")
    ap.add_argument("--work", default=os.path.join(ROOT, "build", "mutation"),
                    help="scratch folder (default build/mutation of the tree)")
    ap.add_argument("--mutations", default=os.path.join(HERE, "mutations.tsv"))
    ap.add_argument("--all-stages", action="store_true",
                    help="run every stage for a killed mutant too (all killing tests)")
    ap.add_argument("--check", action="store_true",
                    help="only check that every snippet occurs once in src/, then exit")
    a = ap.parse_args()
    if not 1 <= a.jobs <= 64:
        ap.error("--jobs must be within 1..64")

    muts = read_mutations(a.mutations)
    bad = check_mutations(muts, ROOT)
    if bad:
        for b in bad:
            sys.stderr.write(f"run_mutations: {b}\n")
        return 1
    if a.check:
        log(f"{len(muts)} mutations, every snippet found once")
        return 0
    if a.only:
        unknown = set(a.only) - {m["id"] for m in muts}
        if unknown:
            ap.error(f"unknown mutant ids {sorted(unknown)}")
        muts = [m for m in muts if m["id"] in a.only]
    elif a.list == "short":
        muts = [m for m in muts if "short" in m["lists"]]

    t_start = time.time()
    work = os.path.abspath(a.work)
    copy, bdir = os.path.join(work, "src-copy"), os.path.join(work, "build")
    os.makedirs(copy, exist_ok=True)
    n = sync_copy(ROOT, copy)
    log(f"run_mutations: {len(muts)} mutants; source copy {copy} ({n} files updated)")
    configure(copy, bdir, a.jobs)
    targets = build_targets(bdir)

    # the unmutated tree must build and pass every stage
    t0 = time.time()
    rc, out = build(bdir, targets, a.jobs)
    if rc != 0:
        sys.stderr.write(out[-4000:])
        raise SystemExit("run_mutations: the unmutated tree does not build")
    log(f"baseline build {time.time() - t0:.0f} s")
    outcome, killers, _, times = run_stages(bdir, a.jobs, True)
    if outcome != "survived":
        raise SystemExit(f"run_mutations: the unmutated tree fails {killers}")
    log(f"baseline tests pass: {times}")

    results = []
    for i, m in enumerate(muts, 1):
        t0 = time.time()
        text = apply(copy, m)
        try:
            rc, out = build(bdir, targets, a.jobs)
            build_s = round(time.time() - t0, 1)
            if rc != 0:
                tail = [l for l in out.splitlines() if "error" in l.lower()][:3]
                r = dict(outcome="build-error", killers=tail, stage="build", times={})
            else:
                o, k, s, tm = run_stages(bdir, a.jobs, a.all_stages)
                r = dict(outcome=o, killers=k, stage=s, times=tm)
        finally:
            restore(copy, m, text)
        res = {"id": m["id"], "file": m["file"], "expect": m["expect"], "breaks": m["breaks"],
               "outcome": r["outcome"], "stage": r["stage"], "killers": r["killers"],
               "build_s": build_s, "test_s": r["times"]}
        results.append(res)
        log(f"[{i}/{len(muts)}] {m['id']}: {r['outcome']} {' '.join(r['killers'])} "
            f"({time.time() - t0:.0f} s)")
        write_results(work, results, a.list if not a.only else "only", time.time() - t_start)

    # leave the scratch build at the original sources
    rc, _ = build(bdir, targets, a.jobs)
    summary = write_results(work, results, a.list if not a.only else "only", time.time() - t_start)
    log(f"score {summary['score']}; {summary['killed']} killed, {summary['timeout']} timeout, "
        f"{summary['survived']} survived, {summary['build_error']} build errors "
        f"({summary['seconds']:.0f} s); {os.path.join(work, 'results-' + summary['list'] + '.md')}")
    bad = [r for r in results if r["expect"] == "kill" and r["outcome"] in ("survived", "build-error")]
    for r in bad:
        log(f"run_mutations: {r['id']} must be killed but {r['outcome']} ({r['breaks']})")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
