#!/usr/bin/env python3
"""Checks the size limits of the house style: no source file under src/ longer than 600 lines,
no function longer than 120 lines (RunAlgorithm1, which follows the paper's listing, excepted).

  scripts/check_sizes.py            print the violations (exit 1 when there are any)
  scripts/check_sizes.py --report   also print the largest file and the longest functions

A function is an outermost brace block that is not a namespace, class, struct, union, enum,
extern block or an initialiser (`= {`, `({`); its length counts the lines from its signature's
first line to its closing brace. Strings, characters and comments are skipped."""
import os
import re
import sys

MAX_FILE = 600
MAX_FUNCTION = 120
EXEMPT = {"RunAlgorithm1"}
ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
CONTAINER = re.compile(r"\b(namespace|class|struct|union|enum)\b[^;{}()]*$|extern\s+\"C\"\s*$")


def strip(text):
    """The text with comments, strings and character literals blanked (newlines kept)."""
    out, i, n = [], 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            out.append(" " * (j - i))
            i = j
        elif text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
        elif text.startswith('R"', i):
            m = re.match(r'R"([^(]*)\(', text[i:])
            if not m:
                out.append(c)
                i += 1
                continue
            end = ")" + m.group(1) + '"'
            j = text.find(end, i + m.end())
            j = n if j < 0 else j + len(end)
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
        elif c in "\"'":
            j = i + 1
            while j < n and text[j] != c and text[j] != "\n":
                j += 2 if text[j] == "\\" else 1
            j = min(j + 1, n)
            out.append(" " * (j - i))
            i = j
        else:
            out.append(c)
            i += 1
    return "".join(out)


def functions(text):
    """(name, first line, last line) of every function body in the file (1-based lines)."""
    s = strip(text)
    found = []
    stack = []  # for each open brace: 'container', 'function' or 'inner'
    start = 0  # where the current statement began (after the last ; { or })
    for i, c in enumerate(s):
        if c == "{":
            head = s[start:i]
            in_function = any(k != "container" for k, _, _ in stack)
            if in_function:
                kind = "inner"
            elif CONTAINER.search(head.strip()) or re.search(r"(=|\(|,|\{)\s*$", head.strip()) \
                    or not head.strip():
                kind = "container" if CONTAINER.search(head.strip()) else "data"
            else:
                kind = "function"
            name = ""
            if kind == "function":
                m = re.findall(r"([A-Za-z_~][A-Za-z_0-9:~]*)\s*\(", head)
                name = m[0] if m else head.strip().split()[-1] if head.strip() else "?"
                name = name.split("::")[-1]
                first = s.count("\n", 0, start + len(head) - len(head.lstrip())) + 1
            else:
                first = 0
            stack.append((kind, name, first))
            start = i + 1
        elif c == "}":
            if stack:
                kind, name, first = stack.pop()
                if kind == "function":
                    found.append((name, first, s.count("\n", 0, i) + 1))
            start = i + 1
        elif c == ";":
            if not any(k != "container" for k, _, _ in stack):
                start = i + 1
        elif c == ":" and not stack_in_function(stack):
            # access specifiers and constructor initialiser lists keep the statement going
            pass
    return found


def stack_in_function(stack):
    return any(k != "container" for k, _, _ in stack)


def main():
    report = "--report" in sys.argv
    problems, files, funcs = [], [], []
    for base in ("src",):
        for dirpath, _, names in os.walk(os.path.join(ROOT, base)):
            for name in sorted(names):
                if not name.endswith((".cc", ".h")):
                    continue
                path = os.path.join(dirpath, name)
                rel = os.path.relpath(path, ROOT)
                text = open(path, encoding="utf-8").read()
                lines = text.count("\n")
                files.append((lines, rel))
                if lines > MAX_FILE:
                    problems.append(f"{rel}: {lines} lines (at most {MAX_FILE})")
                for fname, first, last in functions(text):
                    length = last - first + 1
                    funcs.append((length, f"{rel}:{first} {fname}"))
                    if length > MAX_FUNCTION and fname not in EXEMPT:
                        problems.append(f"{rel}:{first}: function {fname} is {length} lines "
                                        f"(at most {MAX_FUNCTION})")
    if report:
        files.sort(reverse=True)
        funcs.sort(reverse=True)
        print("largest files:", ", ".join(f"{r} {n}" for n, r in files[:3]))
        print("longest functions:", ", ".join(f"{r} {n}" for n, r in funcs[:5]))
    for p in problems:
        print("sizes:", p)
    if problems:
        print(f"sizes: {len(problems)} over the limits", file=sys.stderr)
        return 1
    print(f"sizes: {len(files)} source files within {MAX_FILE} lines, every function within "
          f"{MAX_FUNCTION} lines")
    return 0


if __name__ == "__main__":
    sys.exit(main())
