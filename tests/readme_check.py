#!/usr/bin/env python3
"""Every command and option the docs name exists.

usage: readme_check.py GRANFLOW DOC.md...

Finds each invocation `granflow CMD ...` (also build/tools/granflow,
granflow-host and granflow-plan) in the documents: in code blocks, with
their continuation lines, and in inline code. CMD must be a command that
`granflow --help` lists, and every --option after it (up to the end of the
invocation) one that `granflow CMD --help` lists. Prints a line per
document and each miss with its file and line; exits 1 on a miss.
"""
import os
import re
import subprocess
import sys

INVOKE = re.compile(r'(?:^|[\s`(/$])(granflow(?:-host|-plan)?)(?=\s|$|`)')


def help_text(gf, args):
    p = subprocess.run([gf] + args, capture_output=True, text=True)
    if p.returncode != 0:
        raise SystemExit(f"readme_check: {' '.join([gf] + args)} exited {p.returncode}: {p.stderr.strip()}")
    return p.stdout


def known_options(text):
    return set(re.findall(r'(?<![\w-])(--[a-z][a-z0-9-]*|-[a-zA-Z])(?![\w-])', text))


def invocations(path):
    """(line number, text) of every invocation: code-block commands joined
    over their backslash continuations, and inline code spans."""
    lines = open(path, encoding='utf-8').read().split('\n')
    out, in_block, i = [], False, 0
    while i < len(lines):
        line = lines[i]
        if line.lstrip().startswith('```'):
            in_block = not in_block
            i += 1
            continue
        if in_block:
            start, text = i + 1, line
            while text.rstrip().endswith('\\') and i + 1 < len(lines):
                i += 1
                text = text.rstrip()[:-1] + ' ' + lines[i]
            text = text.split('#', 1)[0] if not text.lstrip().startswith('#') else ''
            out.append((start, text))
        else:
            for span in re.findall(r'`([^`]+)`', line):
                out.append((i + 1, span))
        i += 1
    return out


def main():
    if len(sys.argv) < 3:
        raise SystemExit(__doc__)
    gf = sys.argv[1]
    commands = set(re.findall(r'^  ([a-z][a-z-]+)\s', help_text(gf, ['--help']), re.M))
    if 'run' not in commands or 'mix' not in commands:
        raise SystemExit(f"readme_check: no command list in granflow --help: {sorted(commands)}")
    progs = {'granflow-host': gf.replace('granflow', 'granflow-host') if gf.endswith('granflow') else None,
             'granflow-plan': gf.replace('granflow', 'granflow-plan') if gf.endswith('granflow') else None}
    cache, misses = {}, 0
    for doc in sys.argv[2:]:
        seen = 0
        for lineno, text in invocations(doc):
            for m in INVOKE.finditer(text):
                prog = m.group(1)
                rest = text[m.end():]
                # the invocation ends at the next command of a pipe or list
                rest = re.split(r'\s(?:\||&&|;|\|\|)\s', rest)[0]
                nxt = INVOKE.search(rest)
                if nxt:
                    rest = rest[:nxt.start()]
                words = rest.split()
                if prog == 'granflow':
                    if not words or not re.match(r'^[a-z][a-z-]+$', words[0]):
                        continue      # "granflow" alone, or as a noun
                    cmd = words[0]
                    if cmd not in commands:
                        print(f"{doc}:{lineno}: granflow {cmd}: not a command of granflow --help")
                        misses += 1
                        continue
                    key, args = cmd, [cmd, '--help']
                    exe = gf
                else:
                    exe = progs.get(prog)
                    if not exe or not os.path.exists(exe):
                        continue      # a program this profile does not build
                    key, args = prog, ['--help']
                if key not in cache:
                    cache[key] = known_options(help_text(exe, args))
                seen += 1
                for w in words[1:]:
                    o = re.match(r'^\[?(--[a-z][a-z0-9-]*)', w)
                    if o and o.group(1) not in cache[key]:
                        print(f"{doc}:{lineno}: {prog} {key if prog == 'granflow' else ''} {o.group(1)}: "
                              f"not an option its --help lists")
                        misses += 1
        print(f"readme_check: {doc}: {seen} invocations checked")
    print(f"readme_check: {misses} misses")
    sys.exit(1 if misses else 0)


if __name__ == '__main__':
    main()
