"""Runs the Python example of schemas/detector-export.md as a user would copy it.

    /usr/bin/python3 tests/scripts/run_detector_example.py WEIGHTS(.pt|.onnx) RGB DEPTH OUT.png

The first ```python block of the document is written to a file and run with the four arguments
from a folder outside the repository, with TIMCLR_SCRIPTS naming the repository's scripts/ (as
the document says); exit 0 when it ran and wrote a readable picture of the image's size. Run
from there without TIMCLR_SCRIPTS, it must stop with the message that says where to run it."""
import os
import re
import subprocess
import sys
import tempfile

import cv2

root = os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
text = open(os.path.join(root, "schemas", "detector-export.md"), encoding="utf-8").read()
code = re.search(r"```python\n(.*?)```", text, re.S).group(1)
weights, rgb, depth, out = sys.argv[1:5]
with tempfile.NamedTemporaryFile("w", suffix=".py", delete=False) as f:
    f.write(code)
elsewhere = tempfile.mkdtemp()
args = [sys.executable, f.name] + [os.path.abspath(a) for a in (weights, rgb, depth, out)]
try:
    env = dict(os.environ)
    env.pop("TIMCLR_SCRIPTS", None)
    lost = subprocess.run(args, cwd=elsewhere, env=env, capture_output=True, text=True)
    if lost.returncode == 0 or "set TIMCLR_SCRIPTS" not in lost.stderr:
        sys.exit("outside the repository without TIMCLR_SCRIPTS: expected the message, got " + lost.stderr[-400:])
    env["TIMCLR_SCRIPTS"] = os.path.join(root, "scripts")
    subprocess.run(args, cwd=elsewhere, env=env, check=True)
finally:
    os.unlink(f.name)
    os.rmdir(elsewhere)
picture, source = cv2.imread(out), cv2.imread(rgb)
ok = picture is not None and picture.shape == source.shape
print(f"example on {os.path.basename(weights)}: wrote {out} {picture.shape if picture is not None else None}")
sys.exit(0 if ok else 1)
