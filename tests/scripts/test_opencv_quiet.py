#!/usr/bin/python3
"""OpenCV's own log lines ("[ WARN:0@0.1] global loadsave.cpp ... imread_(...): can't open/read
file") must not land in the middle of timclr's errors, which name the file and the cause
themselves. Two guards: every cv::imread in the sources is preceded, within a few lines, by
check_image_header or an exists() check (so OpenCV is never handed a path that is not there), and
both executables set OpenCV's log level to errors (tools/main.cpp) unless OPENCV_LOG_LEVEL is
set. The first guard is proved to catch an unguarded call on a synthetic source first."""
import os
import re
import sys

SOURCE = os.environ.get("TIMCLR_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
GUARD = re.compile(r"check_image_header\(|exists\(")


def unguarded(lines, name):
    out = []
    for n, line in enumerate(lines):
        if "cv::imread(" in line and not any(GUARD.search(l) for l in lines[max(0, n - 6):n + 1]):
            out.append(f"{name}:{n + 1}: cv::imread without check_image_header or exists() before it")
    return out


def main():
    assert unguarded(["cv::Mat m = cv::imread(p);"], "synthetic"), "the guard check finds nothing"
    assert not unguarded(["check_image_header(p, w);", "cv::Mat m = cv::imread(p);"], "synthetic")
    failures = []
    for top in ("libdata", "liblearn", "tools"):
        for root, _, files in os.walk(os.path.join(SOURCE, top)):
            if os.sep + "synth" in root:  # the generators read only files they wrote
                continue
            for name in files:
                if name.endswith((".cpp", ".hpp")):
                    path = os.path.join(root, name)
                    with open(path, encoding="utf-8") as f:
                        failures += unguarded(f.read().splitlines(), os.path.relpath(path, SOURCE))
    main_cpp = open(os.path.join(SOURCE, "tools", "main.cpp"), encoding="utf-8").read()
    if "setLogLevel(cv::utils::logging::LOG_LEVEL_ERROR)" not in main_cpp:
        failures.append("tools/main.cpp does not set OpenCV's log level to errors")
    for f in failures:
        print(f)
    print(f"opencv quiet: {len(failures)} problems")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
