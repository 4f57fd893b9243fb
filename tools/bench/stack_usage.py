#!/usr/bin/python3
"""stack_usage.py - static worst-case stack depth of a library entry point.

Sums GCC's -fstack-usage figures (.su files, one per source file; the library
is compiled with -fstack-usage) along the deepest path of the call graph,
which is read from `objdump -dr` of the static library (direct calls and
their relocations). A tail call (jmp to a function) counts as a call,
which over-estimates by the caller's frame. Recursion is an error; a call
through a pointer is taken
to reach any function whose address the library takes. Calls out of the library (libm, libc)
count --extern-bytes each (they are not in any .su file; the benchmark's
painted-stack measurement includes them).

  stack_usage.py --su-dir DIR --archive libqmb.a [--root qmb_step] [--json FILE]
"""
import argparse
import glob
import json
import os
import re
import subprocess
import sys


def read_su(d):
    su = {}
    for path in glob.glob(os.path.join(d, "**", "*.su"), recursive=True):
        with open(path) as f:
            for line in f:
                p = line.rstrip("\n").split("\t")
                if len(p) < 3:
                    continue
                name = p[0].rsplit(":", 1)[-1]
                su[name] = max(su.get(name, 0), int(p[1]))
                if "dynamic" in p[2] and "bounded" not in p[2]:
                    su[name + "#unbounded"] = 1
    return su


def call_graph(archive):
    out = subprocess.run(["objdump", "-dr", "--no-show-raw-insn", archive], check=True,
                         capture_output=True, text=True).stdout
    graph, indirect = {}, set()
    mre = re.compile(r"^(\S+):\s+file format")
    fre = re.compile(r"^([0-9a-f]+) <([^>]+)>:$")
    cre = re.compile(r"\tcall\s+(\S+)(?:\s+<([^>+]+)(?:\+0x[0-9a-f]+)?>)?")
    # tail calls: a jump to another function's entry, or through a relocation
    jre = re.compile(r"\tjmp\s+([0-9a-f]+)(?:\s+<([^>]+)>)?$")
    rre = re.compile(r"R_(?:386|X86_64)_(?:PC32|PLT32)\s+(\S+?)(?:-0x[0-9a-f]+)?$")
    are = re.compile(r"R_(?:386_32|X86_64_32S?|X86_64_64)\s+(\S+?)(?:\+(0x[0-9a-f]+))?$")
    ire = re.compile(r"\$(0x[0-9a-f]+)")
    taken = set()
    text_refs = []  # (member, offset into .text)
    offs = {}       # member -> {offset: function}
    member, func, pending, last_insn = None, None, None, ""
    for line in out.splitlines():
        mm = mre.match(line)
        if mm:
            member = mm.group(1)
            offs.setdefault(member, {})
            continue
        m = fre.match(line)
        if m:
            func = m.group(2)
            offs.setdefault(member, {})[int(m.group(1), 16)] = func
            graph.setdefault(func, set())
            pending = None
            continue
        if func is None:
            continue
        t = are.search(line)
        if t:
            if t.group(1) == ".text":
                if t.group(2):
                    text_refs.append((member, int(t.group(2), 16)))
                else:
                    i = ire.search(last_insn)
                    text_refs.append((member, int(i.group(1), 16) if i else 0))
            else:
                taken.add(t.group(1))
            continue
        r = rre.search(line)
        if r and pending is not None:
            graph[func].discard(pending)
            if r.group(1).startswith("."):
                pending = None
                continue
            graph[func].add(r.group(1))
            pending = None
            continue
        last_insn = line
        j = jre.search(line)
        if j:
            lab = j.group(2) or ""
            if lab and "+" not in lab and lab != func:
                graph[func].add(lab)  # a tail call (counted as a call: conservative)
                pending = None
            else:
                pending = "#jmp"      # a relocation may follow (external tail call)
            continue
        c = cre.search(line)
        if c:
            tgt = c.group(1)
            if tgt.startswith("*"):
                indirect.add(func)
                pending = None
                continue
            name = c.group(2) or tgt
            graph[func].add(name)
            pending = name
        else:
            pending = None
    for mem, off in text_refs:
        f = offs.get(mem, {}).get(off)
        if f:
            taken.add(f)
    for f in graph:
        graph[f].discard(f)  # self references from unrelocated local labels
    # a call through a pointer may reach any function whose address is taken
    taken = {f for f in taken if f in graph}
    for f in indirect:
        graph[f] |= taken
    return graph, indirect, taken


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--su-dir", required=True)
    ap.add_argument("--archive", required=True)
    ap.add_argument("--root", default="qmb_step")
    ap.add_argument("--extern-bytes", type=int, default=0)
    ap.add_argument("--json")
    a = ap.parse_args(argv)
    su = read_su(a.su_dir)
    graph, indirect, taken = call_graph(a.archive)
    memo, externs, onpath = {}, set(), set()

    def depth(f):
        if f in memo:
            return memo[f]
        if f in onpath:
            raise SystemExit("stack_usage: recursion through %s" % f)
        if f not in su and f not in graph:
            externs.add(f)
            return (a.extern_bytes, [f + " (extern)"])
        onpath.add(f)
        best = (0, [])
        for g in sorted(graph.get(f, ())):
            d = depth(g)
            if d[0] > best[0]:
                best = d
        onpath.discard(f)
        res = (su.get(f, 0) + best[0], [f] + best[1])
        memo[f] = res
        return res

    total, path = depth(a.root)
    res = {"root": a.root, "stack_bytes": total, "path": path,
           "frames": [{"function": f, "bytes": su.get(f.split(" ")[0], a.extern_bytes)}
                      for f in path],
           "extern": sorted(externs), "indirect_calls_in": sorted(indirect),
           "address_taken": sorted(taken),
           "unbounded": sorted(k[:-10] for k in su if k.endswith("#unbounded"))}
    if a.json:
        with open(a.json, "w") as f:
            json.dump(res, f, indent=1)
    print("static stack depth of %s: %d bytes (+%d per call out of the library)" % (
        a.root, total, a.extern_bytes))
    for fr in res["frames"]:
        print("  %6d  %s" % (fr["bytes"], fr["function"]))
    if externs:
        print("  calls out of the library: %s" % ", ".join(sorted(externs)))
    if indirect:
        print("  calls through pointers in %s: taken to reach any of %s" % (
            ", ".join(sorted(indirect)), ", ".join(sorted(taken)) or "(none found)"))
    if res["unbounded"]:
        print("  WARNING: unbounded dynamic stack in %s" % ", ".join(res["unbounded"]))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
