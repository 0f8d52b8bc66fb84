#!/usr/bin/python3
"""Every document the README points at is in the repository: each markdown link and each
`path/like.md` in backquotes must name an existing file or folder inside the checkout.
Links to web addresses or outside the repository fail too: a clone must hold its own docs."""
import os
import re
import sys

SOURCE = os.environ.get("TIMCLR_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))


def references(text):
    """(line number, target) of each markdown link and each backquoted repository path."""
    out = []
    in_code = False
    for n, line in enumerate(text.splitlines(), 1):
        if line.startswith("```"):
            in_code = not in_code
            continue
        if in_code:
            continue  # commands and their placeholders, checked by test_readme_commands
        for m in re.finditer(r"\]\(([^)\s]+)\)", line):
            out.append((n, m.group(1)))
        for m in re.finditer(r"`([^`\s]+)`", line):
            token = m.group(1)
            if re.search(r"\.(md|json|txt|yaml|py|sh)$", token) and "/" in token and "*" not in token:
                out.append((n, token))
    return out


def problem(target, root):
    if re.match(r"[a-z][a-z0-9+.-]*:", target):
        return "points outside the repository (a web address)"
    path = target.split("#", 1)[0]
    if not path:
        return None  # a link to a heading of the README itself
    full = os.path.realpath(os.path.join(root, path))
    if os.path.commonpath([full, os.path.realpath(root)]) != os.path.realpath(root):
        return "points outside the repository"
    if not os.path.exists(full):
        return "names a file that does not exist in the repository"
    return None


def main():
    root = os.path.realpath(SOURCE)
    with open(os.path.join(root, "README.md"), encoding="utf-8") as f:
        text = f.read()
    refs = references(text)
    failures = [f"README.md:{n}: {t}: {p}" for n, t in refs if (p := problem(t, root))]
    # The checker itself must catch what it is for.
    assert problem("../shared/DESIGN.md", root), "an outside path went unnoticed"
    assert problem("schemas/no-such-file.md", root), "a missing file went unnoticed"
    assert problem("https://example.org/x", root), "a web address went unnoticed"
    assert problem("schemas/pair-shards.md", root) is None, "an existing file was rejected"
    if not any(t.startswith("docs/") for _, t in refs):
        failures.append("README.md: the Docs section links no file under docs/")
    for f in failures:
        print(f)
    print(f"checked {len(refs)} references: {len(failures)} problems")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
