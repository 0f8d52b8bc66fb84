#!/usr/bin/python3
"""No function in liblearn/ or tools/ is longer than 80 lines, signature to closing brace: a
longer one is split into named steps. ALLOWED lists the exceptions, each with its reason (a
flat dispatch table reads best whole). The scanner finds a definition as a line ending in
`) {` (or `) const {`, `) override {`, a trailing `-> T {`) that is not a control statement, a
lambda or a constructor's initialiser list, and counts to the brace that closes it, strings and
comments stripped. It first proves on synthetic sources that it finds a long function, a long
method inside a class and a long function with a multi-line signature, and that it skips a
long `if` block and a lambda, so a broken scanner cannot pass silently."""
import glob
import os
import re
import sys

SOURCE = os.environ.get("TIMCLR_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
LIMIT = 80
# file: the first line of the function's signature line as the scanner sees it
ALLOWED = {
    ("liblearn/io/pickle.cpp", "ValuePtr run() {"): "the pickle interpreter: one flat switch over the opcodes",
}
CONTROL = re.compile(r"^\s*(if|for|while|switch|catch|else|do|return|try)\b")
SIGNATURE = re.compile(
    r"^\s*[A-Za-z_~].*\)\s*(const)?\s*(noexcept)?\s*(override)?\s*(final)?\s*(->\s*[\w:<>,\s]+)?\s*\{\s*(//.*)?$")


def code_of(line):
    line = re.sub(r'"([^"\\]|\\.)*"', '""', line)
    line = re.sub(r"'([^'\\]|\\.)*'", "''", line)
    return line.split("//")[0]


def long_functions(text, limit=LIMIT):
    """(first line number, lines, signature line) of every definition longer than `limit`."""
    lines = text.split("\n")
    found = []
    for i, line in enumerate(lines):
        if not SIGNATURE.match(line) or CONTROL.match(line) or "](" in line or "= [" in line:
            continue
        if line.strip().startswith(":"):
            continue
        depth, j = 0, i
        while j < len(lines):
            code = code_of(lines[j])
            depth += code.count("{") - code.count("}")
            if depth <= 0:
                break
            j += 1
        if j - i + 1 > limit:
            found.append((i + 1, j - i + 1, line.strip()))
    return found


def self_test():
    body = "\n".join("  x += %d;" % k for k in range(90))
    cases = {
        "function": ("int f(int x) {\n" + body + "\n  return x;\n}\n", 1),
        "method": ("class A {\n public:\n  int g(int x) const {\n" + body + "\n    return x;\n  }\n};\n", 1),
        "multi-line signature": ("int h(int x,\n      int y) {\n" + body + "\n  return x;\n}\n", 1),
        "a long if is not a function": ("  if (x) {\n" + body + "\n  }\n", 0),
        "a lambda is not a function": ("  auto l = [&](int x) {\n" + body + "\n  };\n", 0),
        "short": ("int k() {\n  return 1;\n}\n", 0),
    }
    for name, (text, expected) in cases.items():
        got = len(long_functions(text))
        if got != expected:
            print("self-test failed: %s: %d long functions found, expected %d" % (name, got, expected))
            sys.exit(1)


def main():
    self_test()
    problems, scanned = [], 0
    for folder in ("liblearn", "tools"):
        for path in sorted(glob.glob(os.path.join(SOURCE, folder, "**", "*.[ch]pp"), recursive=True)):
            rel = os.path.relpath(path, SOURCE)
            scanned += 1
            for line, n, signature in long_functions(open(path, encoding="utf-8").read()):
                if (rel, signature) in ALLOWED:
                    continue
                problems.append("%s:%d: %d lines (at most %d): %s" % (rel, line, n, LIMIT, signature))
    for p in problems:
        print(p)
    if problems:
        sys.exit(1)
    print("ok: %d files of liblearn/ and tools/, no function over %d lines (%d allowed: %s)" %
          (scanned, LIMIT, len(ALLOWED), "; ".join(ALLOWED.values())))


if __name__ == "__main__":
    main()
