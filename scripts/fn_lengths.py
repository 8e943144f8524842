#!/usr/bin/env python3
"""Lists the functions of the Rust sources longer than a limit (issue 29: none in src/ over 120).

A function's length is counted from the line of its `fn` keyword to the line of the brace that
closes its body, both included (doc comments and attributes above it are not counted). Braces
inside string and character literals and comments are skipped; nested functions and closures
count towards the function that holds them, and are also listed on their own.

Usage: scripts/fn_lengths.py [--limit N] [--top K] [PATH ...]   (default: --limit 120 src)
Exit status 1 when a function is over the limit.
"""

import argparse
import re
import sys
from pathlib import Path

FN = re.compile(r"\bfn\s+([A-Za-z_][A-Za-z0-9_]*)")


def code_chars(text):
    """Yields (index, char) of the characters outside comments and string/char literals."""
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            i = n if j < 0 else j
            continue
        if text.startswith("/*", i):
            depth, i = 1, i + 2
            while i < n and depth:
                if text.startswith("/*", i):
                    depth, i = depth + 1, i + 2
                elif text.startswith("*/", i):
                    depth, i = depth - 1, i + 2
                else:
                    i += 1
            continue
        raw = re.match(r'(?:b?r)(#*)"', text[i : i + 40]) if c in "rb" else None
        if raw and (i == 0 or not (text[i - 1].isalnum() or text[i - 1] == "_")):
            end = '"' + raw.group(1)
            j = text.find(end, i + raw.end())
            i = n if j < 0 else j + len(end)
            continue
        if c == '"':
            i += 1
            while i < n and text[i] != '"':
                i += 2 if text[i] == "\\" else 1
            i += 1
            continue
        if c == "'":
            # A char literal ('x', '\n', '\u{..}'), not a lifetime ('a).
            m = re.match(r"'(\\.[^']*|[^\\'])'", text[i : i + 12])
            if m:
                i += m.end()
                continue
        yield i, c
        i += 1


def functions(path):
    """(name, first line, last line) of every function with a body in the file."""
    text = path.read_text()
    line_of = [0] * (len(text) + 1)
    line = 1
    for k, ch in enumerate(text):
        line_of[k] = line
        if ch == "\n":
            line += 1
    code = list(code_chars(text))
    stripped = "".join(c for _, c in code)
    where = [k for k, _ in code]
    out = []
    for m in FN.finditer(stripped):
        # The body opens at the first `{` after the signature, unless a `;` comes first
        # (a trait method without a body).
        depth, k, opened = 0, m.end(), False
        while k < len(stripped):
            ch = stripped[k]
            if not opened and ch == ";" and depth == 0:
                break
            if ch in "([<" and not opened:
                depth += ch != "<"
            elif ch in ")]" and not opened:
                depth -= 1
            elif ch == "{":
                if not opened and depth == 0:
                    opened, depth = True, 1
                elif opened:
                    depth += 1
            elif ch == "}" and opened:
                depth -= 1
                if depth == 0:
                    out.append((m.group(1), line_of[where[m.start()]], line_of[where[k]]))
                    break
            k += 1
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("paths", nargs="*", default=["src"])
    ap.add_argument("--limit", type=int, default=120)
    ap.add_argument("--top", type=int, default=5, help="also list the K longest")
    args = ap.parse_args()
    rows = []
    for p in args.paths:
        files = [Path(p)] if Path(p).is_file() else sorted(Path(p).rglob("*.rs"))
        for f in files:
            for name, a, b in functions(f):
                rows.append((b - a + 1, f"{f}:{a}", name))
    rows.sort(reverse=True)
    for length, at, name in rows[: args.top]:
        print(f"{length:5d}  {name}  {at}")
    over = [r for r in rows if r[0] > args.limit]
    print(f"{len(rows)} functions, {len(over)} over {args.limit} lines")
    return 1 if over else 0


if __name__ == "__main__":
    sys.exit(main())
