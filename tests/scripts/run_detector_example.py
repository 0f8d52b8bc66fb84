"""Runs the Python example of schemas/detector-export.md as a user would copy it.

    /usr/bin/python3 tests/scripts/run_detector_example.py WEIGHTS(.pt|.onnx) RGB DEPTH OUT.png

The first ```python block of the document is written to a file and run from the repository's
root with the four arguments; exit 0 when it ran and wrote a readable picture of the image's
size."""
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
try:
    subprocess.run([sys.executable, f.name, weights, rgb, depth, out], cwd=root, check=True)
finally:
    os.unlink(f.name)
picture, source = cv2.imread(out), cv2.imread(rgb)
ok = picture is not None and picture.shape == source.shape
print(f"example on {os.path.basename(weights)}: wrote {out} {picture.shape if picture is not None else None}")
sys.exit(0 if ok else 1)
