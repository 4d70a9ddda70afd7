#!/usr/bin/env python3
"""Lengths of the functions defined in C++ files (a brace-matching heuristic good enough for
this code base's style: a definition's header ends with '{' at the end of a line, and its body
closes with a '}' at the header's indentation). Prints the longest first.
Usage: tools/function_lengths.py [--over N] FILE...   (exit 1 if any is over N lines)
       tools/function_lengths.py --check                the project's rule, as CI checks it:
         functions in apps/ at most 60 lines, in src/ and include/ at most 80; the functions
         listed in tools/function_lengths_baseline.txt (longer when the rule was first checked)
         may not grow, and leave the list once they fit; a file of apps/ at most 250 lines (the
         CLI parses and wires: the work is in src/) (exit 1 otherwise)"""
import os, re, subprocess, sys

HEADER = re.compile(r'^(\s*)(?=\S)(?!if\b|for\b|while\b|switch\b|else\b|do\b|try\b|catch\b|namespace\b|struct\b|class\b|enum\b|union\b|extern\b)'
                    r'[^;{}=(]*\b([~\w:]+)\s*\([^;]*\)\s*(const)?\s*(noexcept)?\s*(override)?\s*(->\s*[\w:<>, ]+)?\s*\{\s*(//.*)?$')

def functions(path):
    lines = open(path, encoding='utf-8', errors='replace').read().split('\n')
    out = []
    i = 0
    while i < len(lines):
        line = lines[i]
        # a header may span lines (a constructor's initialiser list): join up to 16 lines, to the "{"
        joined, j = line, i
        while not joined.rstrip().endswith('{') and j < i + 16 and j + 1 < len(lines) and not joined.rstrip().endswith(';') \
                and not joined.strip().startswith(('//', '#')) and joined.strip():
            j += 1
            joined += ' ' + lines[j].strip()
        m = HEADER.match(joined) if joined.rstrip().endswith('{') else None
        if m and '(' in joined and not joined.strip().startswith(('//', '#', '*', 'return', '} else')) and '[' not in joined.split('(')[0]:
            indent = m.group(1)
            name = m.group(2)
            depth = 0
            for k in range(i, len(lines)):
                code = re.sub(r'"(\\.|[^"\\])*"', '""', lines[k])
                code = re.sub(r"'(\\.|[^'\\])'", "''", code)
                code = code.split('//')[0]
                depth += code.count('{') - code.count('}')
                if depth <= 0 and k > j - 1 and '}' in code:
                    out.append((k - i + 1, name, path, i + 1))
                    break
            i = j + 1
            continue
        i += 1
    return out

LIMITS = (('apps/', 60), ('src/', 80), ('include/', 80))
APPS_FILE_LINES = 250
BASELINE = 'tools/function_lengths_baseline.txt'

def check():
    root = subprocess.run(['git', 'rev-parse', '--show-toplevel'], capture_output=True, text=True, check=True).stdout.strip()
    os.chdir(root)
    files = subprocess.run(['git', 'ls-files', 'apps', 'src', 'include'], capture_output=True, text=True, check=True).stdout.split()
    over = {}  # (path, name) -> lengths over the limit, longest first
    for path in files:
        if not path.endswith(('.cpp', '.hpp', '.h', '.cc')):
            continue
        limit = next(n for prefix, n in LIMITS if path.startswith(prefix))
        for n, name, _, line in functions(path):
            if n > limit:
                over.setdefault((path, name), []).append((n, line))
    allowed = {}
    for k, text in enumerate(open(BASELINE, encoding='utf-8').read().split('\n'), 1):
        text = text.split('#')[0].strip()
        if not text:
            continue
        fields = text.split()
        if len(fields) != 3 or not fields[2].isdigit():
            sys.exit(f'{BASELINE}:{k}: expected "PATH NAME LINES", got "{text}"')
        allowed.setdefault((fields[0], fields[1]), []).append(int(fields[2]))
    errors = []
    for path in files:
        if path.startswith('apps/') and path.endswith(('.cpp', '.hpp')):
            n = open(path, encoding='utf-8', errors='replace').read().count('\n')
            if n > APPS_FILE_LINES:
                errors.append(f'{path}: {n} lines, over the {APPS_FILE_LINES} of a file of apps/ (move the work to src/programs/)')
    for key, found in sorted(over.items()):
        found.sort(reverse=True)
        caps = sorted(allowed.get(key, []), reverse=True)
        limit = next(n for prefix, n in LIMITS if key[0].startswith(prefix))
        for i, (n, line) in enumerate(found):
            if i >= len(caps):
                errors.append(f'{key[0]}:{line}: {key[1]} is {n} lines, over the limit of {limit}')
            elif n > caps[i]:
                errors.append(f'{key[0]}:{line}: {key[1]} grew to {n} lines ({caps[i]} in {BASELINE}; the limit is {limit})')
    for key, caps in sorted(allowed.items()):
        if len(over.get(key, [])) < len(caps):
            errors.append(f'{BASELINE}: {key[0]} {key[1]} now fits its limit: remove its line')
    for e in errors:
        print(e)
    print(f'function lengths: {sum(len(v) for v in over.values())} over the limit, all in {BASELINE}' if not errors
          else f'function lengths: {len(errors)} problems')
    return 1 if errors else 0

args = sys.argv[1:]
if args == ['--check']:
    sys.exit(check())
over = None
if args and args[0] == '--over':
    over = int(args[1]); args = args[2:]
rows = []
for p in args:
    rows += functions(p)
rows.sort(reverse=True)
bad = [r for r in rows if over is not None and r[0] > over]
for n, name, path, line in (bad if over is not None else rows[:25]):
    print(f'{n:5d}  {path}:{line}  {name}')
sys.exit(1 if bad else 0)
