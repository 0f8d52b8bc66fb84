#!/usr/bin/python3
"""The documents timclr writes match the JSON Schemas in schemas/, checked by a real validator
(python3-jsonschema, installed by scripts/setup): a pair-cache manifest.json and a detection
dataset.json, generated here from synthetic data. The check cannot pass by skipping: a missing
jsonschema module is a failure, and each schema must reject a damaged copy of its document."""
import copy
import json
import os
import subprocess
import sys
import tempfile

SOURCE = os.environ.get("TIMCLR_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
TIMCLR = os.environ.get("TIMCLR", "timclr")

try:
    import jsonschema
except ImportError:
    print("FAIL: python3-jsonschema is missing (scripts/setup installs it); the schema checks cannot run")
    sys.exit(1)


def run(*args):
    r = subprocess.run([TIMCLR, *args], capture_output=True, text=True)
    if r.returncode != 0:
        print("FAIL: timclr %s exited %d: %s" % (" ".join(args), r.returncode, r.stderr))
        sys.exit(1)


def validator(name):
    with open(os.path.join(SOURCE, "schemas", name), encoding="utf-8") as f:
        schema = json.load(f)
    cls = jsonschema.validators.validator_for(schema)
    cls.check_schema(schema)
    if cls is not jsonschema.Draft202012Validator:
        print("FAIL: %s is not read as draft 2020-12 (got %s)" % (name, cls.__name__))
        sys.exit(1)
    return cls(schema)


def check(name, document, damage, shown):
    """The document matches schema `name`, and the damaged copy (damage(doc) mutates it) does not."""
    v = validator(name)
    errors = sorted(v.iter_errors(document), key=lambda e: list(e.path))
    for e in errors:
        print("FAIL: %s does not match schemas/%s at %s: %s" % (shown, name, "/".join(map(str, e.path)), e.message))
    broken = copy.deepcopy(document)
    damage(broken)
    if v.is_valid(broken):
        print("FAIL: schemas/%s accepts a damaged %s" % (name, shown))
        return False
    return not errors


def main():
    ok = True
    with tempfile.TemporaryDirectory(prefix="timclr-schemas-") as tmp:
        ntu, cache = os.path.join(tmp, "ntu"), os.path.join(tmp, "cache")
        run("synth", "ntu", "--out", ntu, "--samples", "4", "--frames", "60", "--size", "320x180")
        run("ntu", "index", "--root", ntu, "--out", os.path.join(tmp, "catalog.json"))
        run("pairs", "build", "--root", ntu, "--catalog", os.path.join(tmp, "catalog.json"), "--out", cache,
            "--size", "64", "--delta-t", "20", "--pairs-per-video", "2", "--threads", "1")
        with open(os.path.join(cache, "manifest.json"), encoding="utf-8") as f:
            manifest = json.load(f)
        ok &= check("pair-cache-manifest.schema.json", manifest, lambda d: d.pop("shards"), "manifest.json")

        ma, dataset = os.path.join(tmp, "ma"), os.path.join(tmp, "dataset.json")
        run("synth", "ma", "--out", ma)
        run("labels", "import", "--format", "ma", "--root", ma, "--out", dataset)
        with open(dataset, encoding="utf-8") as f:
            document = json.load(f)
        if not document.get("annotations"):
            print("FAIL: the imported dataset has no annotations to check")
            ok = False

        def damage(d):
            d["annotations"][0]["bbox"] = "not a box"

        ok &= check("detection-dataset.schema.json", document, damage, "dataset.json")
    if ok:
        print("ok: manifest.json and dataset.json match their schemas; damaged copies are rejected")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
