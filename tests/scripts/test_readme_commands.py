#!/usr/bin/python3
"""Every `timclr ...` line in the README's code blocks runs as written, on generated data.

The README's lines are read, not copied: a renamed flag or verb breaks this test instead of a
newcomer's first try. Each line runs in one working folder, in README order, so that the
files one line writes (dataset.json, catalog.json, CACHE, ...) are the ones the next reads.
What the test fills in:
  - placeholders: NTU (a small synthetic NTU tree made first), CACHE_1 CACHE_2 (worker caches
    of it), DIR after --root (the synthetic fixture of the --format given), DIR anywhere else
    (a fresh folder), I / N after --worker / --workers (0 and 2), "..." (dropped);
  - `a|b|c` alternatives: each one runs (the first last, so the chain continues from it);
  - `[...]` optional parts: the line runs without them, then once more with each of them,
    writing to another --out so the chain is not disturbed (a part that only restates a
    default shown by --help, such as `[--samples 6]`, is checked against that default instead
    of being run again);
  - an --out folder that an earlier line made is removed first (pairs merge wants a fresh one).
Lines that start with `scripts/` are not run here (they build and install)."""
import itertools
import os
import re
import shlex
import shutil
import subprocess
import sys
import tempfile

TIMCLR = os.environ.get("TIMCLR", "timclr")
SOURCE = os.environ.get("TIMCLR_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))


def readme_commands(text):
    """The `timclr ...` commands of the README's code blocks, continuation lines joined and
    `;`-separated commands split, comments dropped."""
    commands, in_code, pending = [], False, ""
    for line in text.splitlines():
        if line.startswith("```"):
            in_code = not in_code
            continue
        if not in_code:
            continue
        line = pending + line.strip()
        if line.endswith("\\"):
            pending = line[:-1] + " "
            continue
        pending = ""
        line = re.sub(r"\s#.*$", "", line)  # a comment after the command
        for part in line.split(" ; "):
            part = part.strip()
            if part.startswith("timclr "):
                commands.append(part)
    return commands


def split_optional(command):
    """(the command without its [...] parts, the list of [...] parts)."""
    optional = re.findall(r"\[([^\[\]]*)\]", command)
    required = re.sub(r"\s*\[[^\[\]]*\]", "", command)
    return required, optional


def alternatives(tokens):
    """Every expansion of tokens holding `a|b|c`, the first alternative last."""
    choices = []
    for t in tokens:
        if "|" in t and not t.startswith("-"):
            options = t.split("|")
            choices.append(options[1:] + options[:1])
        else:
            choices.append([t])
    return [list(c) for c in itertools.product(*choices)]


# A training line runs for 2 steps on tiny views and a tiny network (the flags the README shows
# stay; these values replace theirs), holding half the videos out so `pretrain eval` has pairs.
FAST_TRAINING = {"--max-steps": "2", "--size": "32", "--batch": "4", "--width": "0.125", "--mlp-hidden": "32",
                 "--proj-dim": "16", "--holdout": "0.5", "--threads": "1", "--warmup-epochs": "0"}


# A finetune line: 2 steps at 32 px on a tiny network (the pretrain lines' width, so --init fits).
FAST_FINETUNE = {"--max-steps": "2", "--size": "32", "--batch": "2", "--nominal-batch": "2", "--width": "0.125",
                 "--threads": "1", "--warmup-epochs": "0"}


def fast_training(tokens, overrides=FAST_TRAINING):
    out, k = [], 0
    while k < len(tokens):
        out.append(tokens[k])
        if tokens[k] in overrides and k + 1 < len(tokens):
            out.append(overrides[tokens[k]])
            k += 2
            continue
        k += 1
    for flag, value in overrides.items():
        if flag not in out:
            out += [flag, value]
    return out + (["--quiet"] if "--quiet" not in out else [])


class Runner:
    def __init__(self, work):
        self.work = work
        self.fresh = 0
        self.failures = []
        self.ran = 0

    def fresh_dir(self):
        self.fresh += 1
        return f"out-{self.fresh}"

    def fill(self, tokens, out_prefix=""):
        filled, fmt = [], None
        for k, t in enumerate(tokens):
            prev = tokens[k - 1] if k else ""
            if prev == "--format":
                fmt = t
        for k, t in enumerate(tokens):
            prev = tokens[k - 1] if k else ""
            if t == "...":
                continue
            if t == "DIR":
                t = f"fixture-{fmt}" if prev == "--root" and fmt else self.fresh_dir()
            elif t in ("I", "N") and prev in ("--worker", "--workers"):
                t = "0" if t == "I" else "2"
            elif t.endswith("_samples_with_missing_skeletons.txt"):
                t = os.path.join("NTU", t)
            if prev == "--out" and out_prefix:
                t = out_prefix + t
            filled.append(t)
        if filled[1:2] == ["pretrain"] and filled[2:3] and filled[2].startswith("-"):
            filled = fast_training(filled)
        if filled[1:2] == ["finetune"] and filled[2:3] and filled[2].startswith("-"):
            filled = fast_training(filled, FAST_FINETUNE)
        if filled[1:3] == ["study", "run"]:
            # A table's study takes an hour; the README's line runs on the tiny one.
            filled = [os.path.join(SOURCE, "tests", "data", "study", "tiny.json") if t.startswith("studies/") else t
                      for t in filled] + ["--threads", "1", "--bootstrap", "20"]
        if filled[1:3] == ["bench", "detector"]:
            filled += ["--size", "64", "--iterations", "2", "--warmup", "1", "--width", "0.125"]
        if "--out" in filled and "--resume" not in filled:
            out = os.path.join(self.work, filled[filled.index("--out") + 1])
            if os.path.isdir(out):
                shutil.rmtree(out)
        return filled

    def run(self, line, tokens):
        args = tokens[1:]  # drop "timclr"
        self.ran += 1
        r = subprocess.run([TIMCLR, *args], cwd=self.work, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                           text=True)
        if r.returncode != 0:
            self.failures.append(f"README: {line}\n  ran: timclr {shlex.join(args)}\n  exit {r.returncode}:\n"
                                 + "\n".join("    " + l for l in r.stdout.splitlines()[-8:]))

    def defaults(self, verb):
        """{flag: default} as `timclr <group> <verb> --help` prints them."""
        r = subprocess.run([TIMCLR, *verb, "--help"], stdout=subprocess.PIPE, text=True)
        return dict(re.findall(r"--([a-z0-9-]+) arg \(=([^)]*)\)", r.stdout))

    def run_line(self, line):
        required, optional = split_optional(line)
        base = required.split()
        for expanded in alternatives(base):
            self.run(line, self.fill(expanded))
        defaults = self.defaults(alternatives(base)[-1][1:3])
        for n, part in enumerate(optional):
            words = part.split()
            if len(words) == 2 and words[0].startswith("--") and words[0][2:] in defaults:
                if defaults[words[0][2:]] != words[1]:
                    self.failures.append(f"README: {line}\n  [{part}] is shown as the default, but --help says "
                                         f"{words[0]} defaults to {defaults[words[0][2:]]}")
                continue
            variant = base + part.split()
            for expanded in alternatives(variant)[-1:]:  # the first alternative is enough here
                self.run(line, self.fill(expanded, out_prefix=f"variant{n}-"))


def prepare(work):
    """The inputs the README's placeholders stand for."""
    def timclr(*args):
        r = subprocess.run([TIMCLR, *args], cwd=work, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        if r.returncode != 0:
            sys.exit(f"preparing the placeholders failed: timclr {shlex.join(args)}\n{r.stdout}")

    timclr("synth", "ntu", "--out", "NTU", "--samples", "4", "--frames", "64", "--size", "320x180")
    timclr("ntu", "index", "--root", "NTU", "--out", "prepare-catalog.json")
    for w in range(2):
        timclr("pairs", "build", "--root", "NTU", "--catalog", "prepare-catalog.json", "--out", f"CACHE_{w + 1}",
               "--delta-t", "50", "--pairs-per-video", "4", "--size", "256", "--worker", str(w), "--workers", "2")
    for fmt in ("ma", "iod", "voc", "yolo", "coco"):
        timclr("synth", fmt, "--out", f"fixture-{fmt}", "--images", "12")
    # DET_SHARDS (a labels shards folder), IMG and DEPTH (one RGB-D image of it) for the detector lines.
    timclr("labels", "import", "--format", "ma", "--root", "fixture-ma", "--out", "prepare-ma.json")
    timclr("labels", "shards", "prepare-ma.json", "--size", "64", "--out", "DET_SHARDS")
    shutil.copy(os.path.join(work, "fixture-ma", "Images_RGB", "seq1_000000.png"), os.path.join(work, "IMG"))
    shutil.copy(os.path.join(work, "fixture-ma", "Images_Depth", "seq1_000000.png"), os.path.join(work, "DEPTH"))
    # `eval coco`'s gt.json / results.json: one image, one box, one detection on it.
    import json
    with open(os.path.join(work, "gt.json"), "w") as f:
        json.dump({"images": [{"id": i, "file_name": f"{i}.png", "width": 64, "height": 48} for i in (1, 5, 9)],
                   "annotations": [{"id": 1, "image_id": 1, "category_id": 1, "bbox": [4, 4, 20, 30], "area": 600,
                                    "iscrowd": 0}],
                   "categories": [{"id": 1, "name": "person"}]}, f)
    with open(os.path.join(work, "results.json"), "w") as f:
        json.dump([{"image_id": 1, "category_id": 1, "bbox": [5, 4, 20, 30], "score": 0.9}], f)


def main():
    with open(os.path.join(SOURCE, "README.md"), encoding="utf-8") as f:
        lines = readme_commands(f.read())
    # The parser itself must see what it is for.
    assert split_optional("timclr a --x 1 [--y 2]") == ("timclr a --x 1", ["--y 2"])
    assert alternatives(["--format", "coco|yolo"]) == [["--format", "yolo"], ["--format", "coco"]]
    minimum = int(os.environ.get("TIMCLR_README_MIN_LINES", "15"))
    assert len(lines) >= minimum, f"only {len(lines)} timclr lines found in the README"
    with tempfile.TemporaryDirectory(prefix="timclr-readme-") as work:
        prepare(work)
        runner = Runner(work)
        for line in lines:
            runner.run_line(line)
    for f in runner.failures:
        print(f)
    print(f"README: {len(lines)} lines, {runner.ran} runs, {len(runner.failures)} failed")
    return 1 if runner.failures else 0


if __name__ == "__main__":
    sys.exit(main())
