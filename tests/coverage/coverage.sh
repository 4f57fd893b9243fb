#!/usr/bin/env bash
# coverage.sh ROOT BUILD GCOVR MIN_LINE MIN_BRANCH
# Line and branch coverage of src/ by the unit suites: builds the library
# and the unit suites (no tools) in BUILD with gcc --coverage at -O0, runs
# ctest -L unit there (not the float copy), and reports with gcovr over
# every file of src/ (whatever src/ holds): BUILD/coverage.txt (per file,
# lines and branches), BUILD/coverage.json, BUILD/html/index.html. Prints
# the totals; fails if a unit test fails or a total is below its floor.
set -euo pipefail
if [ $# -ne 5 ]; then
  echo "usage: $0 ROOT BUILD GCOVR MIN_LINE MIN_BRANCH" >&2
  exit 2
fi
root=$1 build=$2 gcovr=$3 min_line=$4 min_branch=$5
cmake -S "$root" -B "$build" -DQMB_BUILD_TOOLS=OFF -DCMAKE_BUILD_TYPE=Debug \
  -DCMAKE_C_FLAGS="--coverage" -DCMAKE_EXE_LINKER_FLAGS="--coverage" >"$build.configure.log" 2>&1 || {
  tail -30 "$build.configure.log"
  exit 1
}
cmake --build "$build" -j 2 >"$build.build.log" 2>&1 || {
  grep -E -A10 "error" "$build.build.log" | head -60
  exit 1
}
find "$build" -name '*.gcda' -delete # counts of this run only
ctest --test-dir "$build" -L '^unit$' -LE '^float$' -j 2 --output-on-failure | tail -4
rm -rf "$build/html" && mkdir -p "$build/html"
cd "$build"
"$gcovr" --root "$root" --object-directory "$build" --filter "$root/src/" \
  --exclude-unreachable-branches \
  --txt "$build/coverage-lines.txt" --json-summary-pretty --json-summary "$build/coverage.json" \
  --html-details "$build/html/index.html" >/dev/null
"$gcovr" --root "$root" --object-directory "$build" --filter "$root/src/" \
  --exclude-unreachable-branches --branches --txt "$build/coverage-branches.txt" >/dev/null
cat "$build/coverage-lines.txt" "$build/coverage-branches.txt" >"$build/coverage.txt"
/usr/bin/python3 - "$build/coverage.json" "$min_line" "$min_branch" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
line, branch = s["line_percent"], s["branch_percent"]
print(f"unit-suite coverage of src/: lines {line:.1f} % ({s['line_covered']} of {s['line_total']}), "
      f"branches {branch:.1f} % ({s['branch_covered']} of {s['branch_total']})")
def pct(v):
    return "  -  " if v is None else f"{v:5.1f}"  # a file without lines or branches
for f in s["files"]:
    print(f"  {f['filename']:<24} lines {pct(f['line_percent'])} %   branches {pct(f['branch_percent'])} %")
bad = []
if line < float(sys.argv[2]): bad.append(f"line coverage {line:.1f} % < {sys.argv[2]} %")
if branch < float(sys.argv[3]): bad.append(f"branch coverage {branch:.1f} % < {sys.argv[3]} %")
if bad:
    print("coverage_unit: FAIL: " + "; ".join(bad)); sys.exit(1)
PY
echo "report: $build/coverage.txt, $build/coverage.json, $build/html/index.html"
