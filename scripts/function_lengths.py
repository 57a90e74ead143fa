#!/usr/bin/env python3
"""Lists C++ function definitions longer than a limit (issue 20, point 6: no function over 80 lines).

    python3 scripts/function_lengths.py --max 80 DIR_OR_FILE...
    python3 scripts/function_lengths.py --all fusion/src/calibration.cc   # every function

A function is found by brace matching on the source with comments, string and character literals
and preprocessor lines blanked out: a `{` at namespace scope or directly inside a class/struct
body whose text since the previous `;`, `{` or `}` holds a `(` (the signature) opens a function
body. Namespaces, `extern "C"` blocks and class/struct/union/enum bodies are looked into;
initializers (`= {...}`, `= [](...) {...}`) are not functions. A lambda or local class inside a
function counts toward the enclosing function. A length counts the lines from the signature's
first line to the closing brace, both included. Prints `file:line: name: N lines` for each one over
--max (every one with --all) and exits 1 if any is over --max, 0 otherwise, 2 on a usage error.
"""

import argparse
import bisect
import os
import re
import sys

SUFFIXES = (".cc", ".cpp", ".cxx", ".h", ".hh", ".hpp")


def blank(text, start, end):
    """text[start:end] with every character but newlines replaced by a space."""
    return "".join(c if c == "\n" else " " for c in text[start:end])


def strip_source(src):
    """The source with comments, literals and preprocessor lines blanked (line numbers kept)."""
    out = []
    i, n = 0, len(src)
    line_start = True
    while i < n:
        c = src[i]
        if line_start and c == "#":
            j = i
            while j < n and (src[j] != "\n" or src[j - 1] == "\\"):
                j += 1
            out.append(blank(src, i, j))
            i = j
            continue
        if c == "\n":
            line_start = True
            out.append(c)
            i += 1
            continue
        if not c.isspace():
            line_start = False
        j = skip_literal_or_comment(src, i)
        if j > i:
            out.append(blank(src, i, j))
            i = j
        else:
            out.append(c)
            i += 1
    return "".join(out)


def skip_literal_or_comment(src, i):
    """The end of the comment or literal starting at i, or i if none starts there."""
    n = len(src)
    if src.startswith("//", i):
        j = src.find("\n", i)
        return n if j < 0 else j
    if src.startswith("/*", i):
        j = src.find("*/", i + 2)
        return n if j < 0 else j + 2
    m = re.match(r'(?:u8|u|U|L)?R"([^(\s]*)\(', src[i:i + 40])
    if m and (i == 0 or not (src[i - 1].isalnum() or src[i - 1] == "_")):
        j = src.find(")" + m.group(1) + '"', i + m.end())
        return n if j < 0 else j + len(m.group(1)) + 2
    c = src[i]
    if c == "'" and i > 0 and src[i - 1].isdigit() and i + 1 < n and src[i + 1].isalnum():
        return i  # a digit separator: 1'000
    if c in "\"'":
        j = i + 1
        while j < n and src[j] != c and src[j] != "\n":
            j += 2 if src[j] == "\\" else 1
        return min(j + 1, n)
    return i


TEMPLATE_HEAD = re.compile(r"^\s*template\s*<")
ACCESS = re.compile(r"\s*(public|private|protected)\s*:(?!:)")


def drop_template_head(header):
    """The header without a leading `template <...>` (angle brackets balanced)."""
    m = TEMPLATE_HEAD.match(header)
    if not m:
        return header
    depth, i = 1, m.end()
    while i < len(header) and depth > 0:
        depth += {"<": 1, ">": -1}.get(header[i], 0)
        i += 1
    return drop_template_head(header[i:])


def classify(header):
    """'scope' (namespace, extern "C", class body), 'function' or 'other' for a `{`'s header."""
    h = ACCESS.sub("", header)
    h = drop_template_head(h).strip()
    if re.match(r"^(inline\s+)?namespace\b", h) or re.match(r"^extern\s*\"?\s*\"?\s*$", h):
        return "scope"
    paren = h.find("(")
    before = h if paren < 0 else h[:paren]
    if re.search(r"\b(class|struct|union|enum)\b", before) and "operator" not in before:
        return "scope"
    if paren < 0:
        return "other"
    if "operator" in before:
        return "function"
    if "=" in before:
        return "other"
    if re.search(r"\[[^\]]*\]\s*$", before):
        return "other"  # a lambda at namespace scope
    return "function"


def function_name(header):
    """The qualified name before the signature's `(`."""
    h = drop_template_head(ACCESS.sub("", header))
    m = re.search(r"((?:[A-Za-z_~][\w]*\s*::\s*)*(?:operator\s*[^\s(]+|~?[A-Za-z_]\w*))\s*\(", h)
    return re.sub(r"\s+", "", m.group(1)) if m else "?"


def line_of(pos, newlines):
    """1-based line of the character at offset pos (newlines: sorted offsets of the newlines)."""
    return bisect.bisect_left(newlines, pos) + 1


def header_start(text, begin, end):
    """Offset of the first non-space character of text[begin:end] after an access specifier."""
    m = ACCESS.match(text, begin, end)
    if m:
        begin = m.end()
    while begin < end and text[begin].isspace():
        begin += 1
    return begin


def find_functions(src):
    """[(line, name, length)] of every function definition in src."""
    text = strip_source(src)
    newlines = [k for k, c in enumerate(text) if c == "\n"]
    stack = []          # per open brace: (kind, start offset of its function, name)
    last = 0            # where the current header begins
    pending = None      # a function whose `{...}` was a member initializer: (start, name)
    found = []
    for k, c in enumerate(text):
        if c == ";":
            if not stack or stack[-1][0] == "scope":
                last, pending = k + 1, None
        elif c == "{":
            if stack and stack[-1][0] not in ("scope", "paren"):
                stack.append(("inner", None, None))
                continue
            header = text[last:k]
            if header.count("(") > header.count(")"):  # `f(Options o = {})`: inside an argument list
                stack.append(("paren", None, None))
                continue
            kind = classify(header) if pending is None else "function"
            start = header_start(text, last, k) if pending is None else pending[0]
            name = function_name(header) if pending is None else pending[1]
            stack.append((kind, start, name))
            pending = None
            last = k + 1
        elif c == "}":
            if not stack:
                continue
            kind, start, name = stack.pop()
            if kind == "paren" or (stack and stack[-1][0] != "scope"):
                continue
            if kind == "function":
                rest = text[k + 1:k + 200].lstrip()
                if rest[:1] in (",", "{"):  # `b_{y},` or `b_{y} {` in a constructor's initializers
                    pending = (start, name)
                    continue
                first = line_of(start, newlines)
                found.append((first, name, line_of(k, newlines) - first + 1))
            last = k + 1
    return found


def source_files(paths):
    for path in paths:
        if os.path.isfile(path):
            yield path
            continue
        if not os.path.isdir(path):
            raise FileNotFoundError(path)
        for root, dirs, files in os.walk(path):
            dirs[:] = sorted(d for d in dirs if not d.startswith(".") and d != "build")
            for f in sorted(files):
                if f.endswith(SUFFIXES):
                    yield os.path.join(root, f)


def main(argv):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--max", type=int, default=80, help="longest allowed function in lines (80)")
    p.add_argument("--all", action="store_true", help="print every function, not only long ones")
    p.add_argument("paths", nargs="+", help="folders (searched for C++ sources) or files")
    args = p.parse_args(argv)
    if args.max < 1:
        p.error("--max must be >= 1")
    over = 0
    try:
        files = list(source_files(args.paths))
    except FileNotFoundError as e:
        p.error("no such file or folder: %s" % e)
    for path in files:
        with open(path, encoding="utf-8", errors="replace") as f:
            src = f.read()
        for line, name, length in find_functions(src):
            if length > args.max:
                over += 1
            if args.all or length > args.max:
                print("%s:%d: %s: %d lines" % (path, line, name, length))
    if over:
        print("%d function(s) over %d lines" % (over, args.max), file=sys.stderr)
    return 1 if over else 0


if __name__ == "__main__":
    try:
        sys.exit(main(sys.argv[1:]))
    except BrokenPipeError:  # `... | head`
        sys.stderr.close()
        sys.exit(1)
