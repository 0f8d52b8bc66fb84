#!/usr/bin/python3
"""Comments and docs that point at a file of this repository must point at one that exists:
every repository path (`liblearn/detect/anchors.hpp`, `tests/scripts/test_x.py`, `schemas/y.md`)
written in a source file, script or document, and every bare header or source name
(`yolo_box.hpp`) in a C++ comment, must name a file or folder of the tree. Names of other
projects' files (pycocotools' cocoeval.py, TUM's associate.py, ...) are listed below. The
check is first proved on synthetic text to catch a dead path and a dead bare name."""
import os
import re
import sys

SOURCE = os.path.abspath(os.environ.get("TIMCLR_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", "..")))
TOPS = ("libdata", "liblearn", "tools", "tests", "scripts", "schemas", "docs", "benchmarks", "studies")
PATH = re.compile(r"(?<![\w./-])((?:%s)/[\w.+/-]*[\w+])" % "|".join(TOPS))
BARE = re.compile(r"(?<![\w./-])([A-Za-z_][\w-]*\.(?:hpp|cpp))\b")
# Files of other projects that comments name on purpose.
EXTERNAL = {"cocoeval.py", "associate.py", "resnet.py", "main_moco.py", "builder.py", "loader.py", "lars.py",
            "distributed_c10d.py", "cmake_pch.hxx", "version.hpp", "loadsave.cpp"}
# Paths that name no file on purpose: the checkers' own synthetic examples.
INTENDED = {("tests/scripts/test_include_cycles.py", "libdata/B"), ("tests/scripts/test_include_cycles.py", "liblearn/B"),
            ("tests/scripts/test_readme_links.py", "schemas/no-such-file.md")}
GLOB_CHARS = set("*?[{<$")


def exists(rel, basenames):
    rel = rel.rstrip(".")
    if any(c in rel for c in GLOB_CHARS):
        return True
    return os.path.exists(os.path.join(SOURCE, rel)) or os.path.exists(os.path.join(SOURCE, rel + ".in"))


def dead(text, name, basenames, cpp):
    out = []
    for n, line in enumerate(text.splitlines(), 1):
        for m in PATH.finditer(line):
            if line[m.end():m.end() + 1] in GLOB_CHARS and m.end() < len(line):  # test_* : a glob
                continue
            if (name, m.group(1)) in INTENDED:
                continue
            if not exists(m.group(1), basenames):
                out.append(f"{name}:{n}: {m.group(1)} does not exist")
        comment = line.split("//", 1)[1] if cpp and "//" in line else None
        if comment is not None:
            for m in BARE.finditer(comment):
                b = m.group(1)
                if b not in basenames and b not in EXTERNAL and not PATH.search(comment):
                    out.append(f"{name}:{n}: {b} names no file of the tree")
    return out


def main():
    names = set()
    files = []
    for root, dirs, fs in os.walk(SOURCE):
        dirs[:] = [d for d in dirs if not d.startswith(".") and d not in ("build", "shared", "out")]
        for f in fs:
            names.add(f)
            files.append(os.path.join(root, f))
    assert dead("// see liblearn/detect/no_such.hpp", "t", names, True), "a dead path passes"
    assert dead("// the box in yolo_box_zzz.hpp", "t", names, True), "a dead bare name passes"
    assert not dead("// see liblearn/detect/anchors.hpp", "t", names, True)
    failures = []
    for path in files:
        rel = os.path.relpath(path, SOURCE)
        if rel.startswith(("studies/results",)) or not rel.endswith(
                (".cpp", ".hpp", ".py", ".sh", ".md", ".txt", ".cmake", ".sbatch", ".yaml")) and "/" in rel and \
                not os.access(path, os.X_OK):
            continue
        if rel.startswith("tests/scripts/test_source_pointers.py"):
            continue
        try:
            text = open(path, encoding="utf-8").read()
        except (UnicodeDecodeError, IsADirectoryError):
            continue
        failures += dead(text, rel, names, rel.endswith((".cpp", ".hpp")))
    for f in failures:
        print(f)
    print(f"source pointers: {len(failures)} dead")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
