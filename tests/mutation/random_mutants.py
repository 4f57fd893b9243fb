#!/usr/bin/python3
"""A random sample of operator mutants of the library, in mutations.tsv form.

The hand-written list (mutations.tsv) plants the bugs a reviewer thinks of;
a random sample finds what nobody thought of. This script lists every
applicable one-token operator change in the code lines of src/*.c
(arithmetic + - * and compound assignments, relational < <= > >= == !=,
logical && || and !, array indices 0 1 2, small integer and fraction
constants), draws N of them with a seed, and writes them as mutants the
runner takes:

  /usr/bin/python3 tests/mutation/random_mutants.py 150 --seed 1 > /tmp/rand.tsv
  /usr/bin/python3 tests/mutation/run_mutations.py --mutations /tmp/rand.tsv \\
      --work build/mutation-random

Every snippet is the mutated line, with up to three lines before it until it
occurs once in its file. Comments and preprocessor lines are skipped. Each
mutant is marked `kill`; a survivor is a gap in the tests or an equivalent
change (README.md: "Random samples" has the classification of the last
sample).
"""
import argparse
import os
import random
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))

OPS = [(' + ', ' - '), (' - ', ' + '), (' * ', ' / '), (' < ', ' <= '), (' <= ', ' < '),
       (' > ', ' >= '), (' >= ', ' > '), (' == ', ' != '), (' != ', ' == '), (' && ', ' || '),
       (' || ', ' && '), (' += ', ' -= '), (' -= ', ' += '), ('!', ''), (' 0.5', ' 0.25'),
       ('[0]', '[1]'), ('[1]', '[2]'), ('[2]', '[0]'), (' 1)', ' 2)'), ('(1 ', '(2 '),
       (' 1;', ' 0;'), ('QMB_R(1)', 'QMB_R(2)')]


def code_lines(lines):
    """(index, code part) of the lines that are code, not comment or preprocessor"""
    out, incomment = [], False
    for i, l in enumerate(lines):
        s = l.strip()
        if incomment:
            if '*/' in s:
                incomment = False
            continue
        if s.startswith('/*'):
            if '*/' not in s:
                incomment = True
            continue
        if not s or s.startswith('#') or s.startswith('//') or s.startswith('*'):
            continue
        out.append((i, l.split('/*')[0]))
    return out


def candidates(root):
    cands = []
    for fn in sorted(os.listdir(os.path.join(root, 'src'))):
        if not fn.endswith('.c'):
            continue
        lines = open(os.path.join(root, 'src', fn)).read().split('\n')
        for i, code in code_lines(lines):
            for a, b in OPS:
                k = 0
                while True:
                    j = code.find(a, k)
                    if j < 0:
                        break
                    k = j + 1
                    if a == '!' and code[j:j + 2] == '!=':
                        continue
                    cands.append((fn, i, j, a, b))
    return cands


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('n', type=int, help='how many mutants')
    ap.add_argument('--seed', type=int, default=1)
    ap.add_argument('--root', default=ROOT)
    a = ap.parse_args()
    cands = candidates(a.root)
    random.seed(a.seed)
    random.shuffle(cands)
    texts = {}
    out, used = [], set()
    for fn, i, j, op, rep in cands:
        if len(out) >= a.n:
            break
        if fn not in texts:
            texts[fn] = open(os.path.join(a.root, 'src', fn)).read()
        text = texts[fn]
        lines = text.split('\n')
        ml = lines[i][:j] + rep + lines[i][j + len(op):]
        for ctx in range(4):
            lo = max(0, i - ctx)
            snip = '\n'.join(lines[lo:i + 1]) + '\n'
            if text.count(snip) == 1:
                break
        else:
            continue
        if '\\' in snip or '\t' in snip:
            continue
        repl = '\n'.join(lines[lo:i] + [ml]) + '\n'
        if (fn, snip, repl) in used:
            continue
        used.add((fn, snip, repl))
        esc = lambda s: s.replace('\n', '\\n')
        mid = 'rand%d_%s_%d_%d' % (a.seed, fn[4:-2] if fn.startswith('qmb_') else fn[:-2], i + 1,
                                   len(out))
        out.append('\t'.join([mid, 'src/' + fn, esc(snip), esc(repl), 'full', 'kill',
                              'random: %r -> %r on line %d' % (op.strip(), rep.strip(), i + 1)]))
    print('# id\tfile\toriginal\treplacement\tlists\texpect\twhat it breaks')
    print('# random_mutants.py %d --seed %d: %d candidates' % (a.n, a.seed, len(cands)))
    print('\n'.join(out))
    sys.stderr.write('random_mutants: %d candidates, %d mutants\n' % (len(cands), len(out)))


if __name__ == '__main__':
    main()
