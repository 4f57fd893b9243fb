#!/usr/bin/python3
"""func_lengths.py - the length of every C function definition, longest first.

Usage: func_lengths.py [--over N] [--top N] [--code] [--files] PATH...

PATH is a C file or a folder (searched for *.c and *.h). A function's length
is the number of lines from the line of its name to its closing brace, both
included (blank and comment lines count: it is what one scrolls through;
with --code only the lines that hold code count).
Each row: lines, file:line, name. --over N keeps the functions longer than N
lines and exits 1 if there is any (a check); --top N prints the N longest
(default: all); --files prints the files' line counts instead, longest first.

The parser is a small lexer, not a compiler: it drops comments, strings,
character literals and preprocessor lines, then takes every brace block at
file level whose header ends in ')' (and is not an initialiser, a struct or
an enum) as a function. Macros that expand to function headers are not seen.
"""
import argparse
import os
import re
import sys

IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


def strip_code(text):
    """Return text with comments, strings, char literals and preprocessor
    lines replaced by spaces (newlines kept, so line numbers stay)."""
    out = []
    i, n = 0, len(text)
    line_start = True
    while i < n:
        c = text[i]
        if line_start and c in " \t":
            out.append(c)
            i += 1
            continue
        if line_start and c == "#":
            # a preprocessor line, with its backslash continuations
            while i < n and text[i] != "\n":
                if text[i] == "\\" and i + 1 < n and text[i + 1] == "\n":
                    out.append(" \n")
                    i += 2
                    continue
                out.append(" ")
                i += 1
            continue
        line_start = False
        if text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
            continue
        if text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            out.append(" " * (j - i))
            i = j
            continue
        if c in "\"'":
            j = i + 1
            while j < n and text[j] != c and text[j] != "\n":
                j += 2 if text[j] == "\\" else 1
            j = min(j + 1, n)
            out.append(c + re.sub(r"[^\n]", " ", text[i + 1 : j - 1]) + c)
            i = j
            continue
        if c == "\n":
            line_start = True
        out.append(c)
        i += 1
    return "".join(out)


def function_name(header):
    """The name of the function whose header (text between the previous
    file-level ';' or '}' and the '{') this is, or None."""
    h = header.strip()
    if not h.endswith(")") or "=" in h:
        return None
    if re.match(r"^(typedef|struct|union|enum)\b", h) and "(" not in h:
        return None
    # the last top-level parenthesised group is the parameter list; the
    # identifier just before it is the name (skips __attribute__((...)))
    depth = 0
    groups = []
    for k, ch in enumerate(h):
        if ch == "(":
            if depth == 0:
                start = k
            depth += 1
        elif ch == ")":
            depth -= 1
            if depth == 0:
                groups.append(start)
    for start in reversed(groups):
        before = h[:start].rstrip()
        m = re.search(r"([A-Za-z_][A-Za-z0-9_]*)$", before)
        if m and m.group(1) == "START_TEST":  # Check's test macro: its argument
            arg = IDENT.search(h, start)
            return "START_TEST(%s)" % (arg.group(0) if arg else "?")
        if m and m.group(1) not in ("__attribute__", "if", "while", "for", "switch"):
            return m.group(1)
    return None


def functions(path, code_only=False):
    """Yield (name, first line, lines) of every function in path; lines
    counts every line, or with code_only the lines with code only."""
    with open(path, encoding="utf-8", errors="replace") as f:
        code = strip_code(f.read())
    code_lines = code.split("\n")
    depth = 0
    header_start = 0
    open_at = None
    name = None
    for k, ch in enumerate(code):
        if ch == "{":
            if depth == 0:
                name = function_name(code[header_start:k])
                open_at = k
                if name:
                    raw = name.split("(")[0]
                    m = re.search(r"\b%s\s*\(" % re.escape(raw), code[header_start:k])
                    name_at = header_start + (m.start() if m else 0)
                    first = code.count("\n", 0, name_at) + 1
            depth += 1
        elif ch == "}":
            depth -= 1
            if depth == 0:
                if name and open_at is not None:
                    last = code.count("\n", 0, k) + 1
                    if code_only:
                        body = code_lines[first - 1 : last]
                        yield name, first, sum(1 for ln in body if ln.strip())
                    else:
                        yield name, first, last - first + 1
                name = None
                header_start = k + 1
            if depth < 0:
                raise SystemExit("%s: unbalanced braces near line %d"
                                 % (path, code.count("\n", 0, k) + 1))
        elif ch == ";" and depth == 0:
            header_start = k + 1


def c_files(paths):
    for p in paths:
        if os.path.isdir(p):
            for root, dirs, files in os.walk(p):
                dirs[:] = sorted(d for d in dirs if not d.startswith("."))
                for fn in sorted(files):
                    if fn.endswith((".c", ".h")):
                        yield os.path.join(root, fn)
        else:
            yield p


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("paths", nargs="+")
    ap.add_argument("--over", type=int, default=None)
    ap.add_argument("--top", type=int, default=None)
    ap.add_argument("--files", action="store_true")
    ap.add_argument("--code", action="store_true")
    a = ap.parse_args()
    if (a.over is not None and a.over < 0) or (a.top is not None and a.top < 1):
        ap.error("--over takes N >= 0, --top N >= 1")
    rows = []
    for path in c_files(a.paths):
        if a.files:
            with open(path, encoding="utf-8", errors="replace") as f:
                text = f.read()
            lines = strip_code(text).split("\n") if a.code else text.splitlines()
            rows.append((sum(1 for ln in lines if ln.strip() or not a.code), path, ""))
            continue
        for name, first, lines in functions(path, a.code):
            rows.append((lines, "%s:%d" % (path, first), name))
    rows.sort(key=lambda r: (-r[0], r[1]))
    if a.over is not None:
        rows = [r for r in rows if r[0] > a.over]
    if a.top is not None:
        rows = rows[: a.top]
    for n, where, name in rows:
        print("%5d  %s  %s" % (n, where, name))
    return 1 if a.over is not None and rows else 0


if __name__ == "__main__":
    sys.exit(main())
