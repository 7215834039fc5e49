#!/usr/bin/env python3
"""Function lengths in the C++ core (issue 35: functions a reader can hold).

    python3 scripts/function-lengths.py [DIR ...] [--max N] [--top N] [--json]

Lists the longest functions of the .cpp and .h files under each DIR (default wasm/core), their
length in lines from the line of the opening brace to the line of the closing one, lambdas and
local classes counted in the function that holds them. Exits 1 when any is longer than --max
(default 200), naming each such function; --json prints those as one JSON array instead (empty
when none is), for tests/js/house.test.js.

The scan is brace counting, not a parser: comments, string and character literals (raw strings
too) are blanked first, keeping the line breaks; a '{' at namespace or class scope opens a
function body when the text since the last ';', '{' or '}' holds a ')' and is not a namespace,
struct, class, enum or union head (template parameter lists and attributes set aside).
Preprocessor lines are ignored (a '#if' around braces is counted as written).
"""
import json
import os
import re
import sys


def blank(m):
    return '\n' * m.group(0).count('\n')


def strip(src):
    # One pass over comments, raw strings, strings and characters, left to right, so that a
    # quote inside a comment (or a '//' inside a string) is read for what it is.
    pattern = re.compile(
        r'//[^\n]*'
        r'|/\*.*?\*/'
        r'|R"(?P<d>[^()\\\s]{0,16})\(.*?\)(?P=d)"'
        r'|"(?:\\.|[^"\\\n])*"'
        r"|'(?:\\.|[^'\\\n])+'",
        re.S)
    src = pattern.sub(lambda m: blank(m) if m.group(0)[0] in '/R' else '""', src)
    # Preprocessor lines (and their continuations).
    return re.sub(r'^[ \t]*#(?:[^\n]*\\\n)*[^\n]*', '', src, flags=re.M)


HEAD_NOT_FUNCTION = re.compile(r'\b(namespace|struct|class|enum|union)\b')


def without_prefixes(head):
    """The head without its template parameter lists and attributes (balanced brackets), so
    that `template <class V>` reads as no class head and `__attribute__((x))` as no name."""
    out, i = [], 0
    pattern = re.compile(r'\btemplate\s*<|\b__attribute__\s*\(')
    while True:
        m = pattern.search(head, i)
        if not m:
            out.append(head[i:])
            return ''.join(out)
        out.append(head[i:m.start()])
        open_, close = ('<', '>') if m.group(0).endswith('<') else ('(', ')')
        depth, j = 1, m.end()
        while j < len(head) and depth:
            depth += {open_: 1, close: -1}.get(head[j], 0)
            j += 1
        out.append(' ')
        i = j


def name_of(head):
    """The function's name, from the text before its body: the name before the first '('."""
    text = ' '.join(head.split())
    m = re.search(r'((?:[A-Za-z_~][\w]*::)*(?:operator\s*\S+?|[A-Za-z_~]\w*))\s*\(', text)
    return m.group(1) if m else text[:80]


def functions(path):
    """(length, path, first line, head) of each outermost function body in the file."""
    with open(path, encoding='utf-8', errors='replace') as fh:
        src = strip(fh.read())
    found = []
    stack = []  # (is a function body or inside one, line of the '{', head)
    last = 0
    line = 1
    for i, c in enumerate(src):
        if c == '\n':
            line += 1
        elif c == '{':
            head = without_prefixes(src[last:i])
            inside = any(s[0] for s in stack)
            is_fn = not inside and ')' in head and not HEAD_NOT_FUNCTION.search(head)
            stack.append((is_fn or inside, is_fn, line, name_of(head)))
            last = i + 1
        elif c == '}':
            if not stack:
                raise SystemExit(f'{path}:{line}: unbalanced braces')
            _, is_fn, first, head = stack.pop()
            if is_fn:
                found.append((line - first + 1, path, first, head))
            last = i + 1
        elif c == ';':
            last = i + 1
    if stack:
        raise SystemExit(f'{path}: unbalanced braces at the end')
    return found


def main(argv):
    dirs, limit, top, as_json = [], 200, 25, False
    it = iter(argv)
    for a in it:
        if a == '--max':
            limit = int(next(it))
        elif a == '--top':
            top = int(next(it))
        elif a == '--json':
            as_json = True
        else:
            dirs.append(a)
    found = []
    for d in dirs or ['wasm/core']:
        for root, subdirs, files in os.walk(d):
            subdirs.sort()
            for f in sorted(files):
                if f.endswith(('.cpp', '.h')):
                    found += functions(os.path.join(root, f))
    found.sort(key=lambda r: (-r[0], r[1], r[2]))
    over = [r for r in found if r[0] > limit]
    if as_json:
        print(json.dumps([{'file': p, 'line': l, 'lines': n, 'head': h} for n, p, l, h in over], indent=1))
    else:
        for n, p, l, h in found[:top]:
            print(f'{n:5d}  {p}:{l}  {h}')
        for n, p, l, h in over:
            print(f'too long: {p}:{l} is {n} lines (at most {limit}): {h}', file=sys.stderr)
    return 1 if over else 0


if __name__ == '__main__':
    sys.exit(main(sys.argv[1:]))
