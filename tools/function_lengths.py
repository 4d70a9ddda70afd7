#!/usr/bin/env python3
"""Lengths of the functions defined in C++ files (a brace-matching heuristic good enough for
this code base's style: a definition's header ends with '{' at the end of a line, and its body
closes with a '}' at the header's indentation). Prints the longest first.
Usage: tools/function_lengths.py [--over N] FILE...   (exit 1 if any is over N lines)"""
import re, sys

HEADER = re.compile(r'^(\s*)(?=\S)(?!if\b|for\b|while\b|switch\b|else\b|do\b|try\b|catch\b|namespace\b|struct\b|class\b|enum\b|union\b|extern\b)'
                    r'[^;{}=]*\b([~\w:]+)\s*\([^;]*\)\s*(const)?\s*(noexcept)?\s*(override)?\s*(->\s*[\w:<>, ]+)?\s*\{\s*(//.*)?$')

def functions(path):
    lines = open(path, encoding='utf-8', errors='replace').read().split('\n')
    out = []
    i = 0
    while i < len(lines):
        line = lines[i]
        # a header may span lines: join up to 4 lines ending in '{'
        joined, j = line, i
        while not joined.rstrip().endswith('{') and j < i + 4 and j + 1 < len(lines) and not joined.rstrip().endswith(';') \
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

args = sys.argv[1:]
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
