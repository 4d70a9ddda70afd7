#!/usr/bin/env python3
"""Runs every example of README.md's Quick start and of every `ulna ... --help` as written, in
a scratch directory (data/ and models/ linked in, build/bin/ulna the binary under test): each
must exit 0. What cannot run here is skipped by name, with the reason printed: root and network
namespaces (sudo, scripts/netns-run.sh), the DDS nodes' viewer (it needs the nodes), the
benchmarks (minutes of timing), `make` (the build itself). A line with --serve gets --exit (it
would serve the finished run until Ctrl-C); `ulna episode view` gets --exit-after 2.
Usage: run_examples.py ULNA_BINARY SOURCE_DIR"""
import os
import re
import subprocess
import sys
import tempfile

ulna, source = sys.argv[1], sys.argv[2]
SKIP = [
    (r'^sudo |scripts/netns-run\.sh', 'needs root and network namespaces, or the DDS nodes (tests/dds/test_four_nodes.cpp runs it)'),
    (r'--compare four\.json', 'compares with the four-node run above'),
    (r'ulna node viewer', 'watches the DDS nodes (the browser test runs it)'),
    (r'ulna bench( |$)', 'a benchmark: minutes of timing (make bench)'),
    (r'^make ', 'the build itself'),
    (r'--session FILE|SESSION|MODEL|FILE\b', 'a placeholder, not a command'),
]


def readme_commands():
    text = open(os.path.join(source, 'README.md')).read()
    block = re.search(r'## Quick start\s*```sh\n(.*?)```', text, re.S).group(1)
    return [('README.md', l.strip()) for l in block.splitlines() if l.strip() and not l.strip().startswith('#')]


def help_commands():
    """The Examples: lines of every command's --help, found by walking the command tree."""
    out, seen = [], set()

    def walk(path):
        if tuple(path) in seen:
            return
        seen.add(tuple(path))
        h = subprocess.run([ulna, *path, '--help'], capture_output=True, text=True).stdout
        examples = False
        for line in h.splitlines():
            if line.strip().startswith('Examples:'):
                examples = True
                continue
            if examples:
                if not line.startswith('  ') or not line.strip():
                    examples = False
                    continue
                cmd = line.strip()
                cmd = re.sub(r'\s+#.*$', '', cmd)
                if re.match(r'^(echo .*\| )?ulna ', cmd):
                    out.append(('ulna ' + ' '.join(path) + ' --help', cmd))
        m = re.search(r'\nSubcommands:\n(.*?)(\n\n|$)', h, re.S)
        if m:
            for line in m.group(1).splitlines():
                name = line.split()[0] if line.strip() else ''
                if name and re.match(r'^[a-z][a-z-]*$', name):
                    walk(path + [name])

    walk([])
    return out


def main():
    work = tempfile.mkdtemp(prefix='ulna-examples-')
    os.makedirs(os.path.join(work, 'build', 'bin'))
    os.symlink(os.path.abspath(ulna), os.path.join(work, 'build', 'bin', 'ulna'))
    for d in ('data', 'models'):
        os.symlink(os.path.join(source, d), os.path.join(work, d))
    env = dict(os.environ, PATH=os.path.join(work, 'build', 'bin') + os.pathsep + os.environ['PATH'])
    failed, ran, skipped = [], 0, 0
    for where, cmd in readme_commands() + help_commands():
        why = next((reason for pattern, reason in SKIP if re.search(pattern, cmd)), None)
        if why:
            print(f'skip  {where}: {cmd}\n      ({why})')
            skipped += 1
            continue
        run = cmd
        if '--serve' in run and '--exit' not in run:
            run += ' --exit'
        if 'episode view' in run and '--exit-after' not in run:  # it serves until Ctrl-C
            run += ' --exit-after 2'
        r = subprocess.run(['bash', '-o', 'pipefail', '-c', run], cwd=work, env=env, capture_output=True, text=True,
                           timeout=300)
        ran += 1
        ok = r.returncode == 0
        print(f'{"ok  " if ok else "FAIL"}  {where}: {cmd}' + ('' if ok else f'\n      exit {r.returncode}: {r.stderr.strip()[-400:]}'))
        if not ok:
            failed.append(cmd)
    print(f'{ran} examples run, {len(failed)} failed, {skipped} skipped')
    return 1 if failed or ran == 0 else 0


sys.exit(main())
