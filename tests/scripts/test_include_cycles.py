#!/usr/bin/python3
"""libdata's and liblearn's folders each form a layered graph: if any file of folder A includes
"libdata/B/..." (or "liblearn/B/..."), A depends on B, and no chain of such dependencies may
lead back to its start. A call is a dependency too, also when no header carries it: a .cpp
that declares a function itself (`LearnerInfo myolov4_learner();`) which another folder's .cpp
defines makes an edge to that folder (the cross-folder call graph that includes alone miss). A sub-folder is a node of its own (annotations/formats is not annotations): it may
depend on its parent, never the parent on it, and FORBIDDEN lists edges between siblings that
must not exist. The script first proves on small synthetic graphs that it finds a cycle, a
parent including its sub-folder and a forbidden edge (so a broken detector cannot pass
silently), then builds the real graph and prints every violation it finds."""
import os
import re
import sys

SOURCE = os.environ.get("TIMCLR_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
INCLUDE = re.compile(r'^\s*#\s*include\s+"libdata/((?:[^/"]+/)+)[^/"]+"')
# A function declared at namespace scope in a .cpp (no body): `Type name(args);`
LOCAL_DECL = re.compile(r"^[A-Za-z_][\w:<>,&* ]*[\s*&]([A-Za-z_]\w*)\([^;{}]*\);\s*$")
# A function defined at namespace scope: `Type name(args) {` (or `) const {`)
DEFINITION = re.compile(r"^[A-Za-z_][\w:<>,&* ]*[\s*&:]([A-Za-z_]\w*)\([^;]*\)\s*(?:const\s*)?\{\s*$")

# (from, to): sibling edges that are not allowed, with the reason printed on failure.
FORBIDDEN = {
    ("annotations/operations", "annotations/formats"):
        "dataset operations work on the unified record only, never on a file format",
}


# liblearn: the training engine knows no method, and the models no job.
LEARN_FORBIDDEN = {
    ("train", "learners"): "the training loop (train/) knows no method: its vocabulary is train/step.hpp",
    ("train", "detect"): "the training loop (train/) knows no method",
    ("detect", "learners"): "the detector is not a contrastive learner (its options: libdata/core/options.hpp)",
    ("learners", "detect"): "the contrastive learners know no detector",
    ("learners", "pretrain"): "methods know no job",
    ("detect", "finetune"): "methods know no job",
}


def folder_graph(libdata_dir, library="libdata"):
    """{folder: {folder it includes or calls: first 'file:line' that does so}}, self-edges left out.
    Folders are paths below the library ('core', 'annotations/formats')."""
    include = re.compile(r'^\s*#\s*include\s+"%s/((?:[^/"]+/)+)[^/"]+"' % library)
    graph, declared, defined = {}, [], {}
    for root, _, files in os.walk(libdata_dir):
        rel = os.path.relpath(root, libdata_dir)
        if rel == ".":
            continue
        folder = rel.replace(os.sep, "/")
        graph.setdefault(folder, {})
        for name in sorted(files):
            if not name.endswith((".hpp", ".cpp", ".h", ".hpp.in")):
                continue
            path = os.path.join(root, name)
            with open(path, encoding="utf-8") as f:
                for n, line in enumerate(f, 1):
                    m = include.match(line)
                    target = m.group(1).rstrip("/") if m else None
                    if target and target != folder:
                        where = "%s:%d" % (os.path.relpath(path, libdata_dir), n)
                        graph[folder].setdefault(target, where)
                    if name.endswith(".cpp"):
                        d = LOCAL_DECL.match(line)
                        if d and not line.startswith(("return", "using", "static_assert")):
                            declared.append((folder, d.group(1), "%s:%d" % (os.path.relpath(path, libdata_dir), n)))
                        b = DEFINITION.match(line)
                        if b:
                            defined.setdefault(b.group(1), set()).add(folder)
    add_call_edges(graph, declared, defined)
    return graph


def add_call_edges(graph, declared, defined):
    """An edge from each folder that declares a function itself to the folder(s) defining it."""
    for folder, function, where in declared:
        for target in sorted(defined.get(function, ())):
            if target != folder:
                graph.setdefault(folder, {}).setdefault(target, where + " (declares " + function + "(), defined there)")


def layering_violations(graph, forbidden):
    """One line per edge from a folder into one of its own sub-folders, and per edge listed in
    `forbidden`; sorted."""
    lines = []
    for a in sorted(graph):
        for b in sorted(graph[a]):
            if b.startswith(a + "/"):
                lines.append("%s includes its sub-folder %s (%s): a sub-folder builds on its parent, "
                             "never the other way round" % (a, b, graph[a][b]))
            elif (a, b) in forbidden:
                lines.append("%s includes %s (%s): %s" % (a, b, graph[a][b], forbidden[(a, b)]))
    return lines


def find_cycles(graph):
    """One cycle (list of nodes, first == last) per strongly connected component that has
    more than one node; deterministic order."""
    index, low, on_stack, stack, sccs = {}, {}, set(), [], []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, {})):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            scc = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                scc.append(w)
                if w == v:
                    break
            if len(scc) > 1:
                sccs.append(sorted(scc))

    for v in sorted(graph):
        if v not in index:
            visit(v)

    cycles = []
    for scc in sccs:
        members = set(scc)
        start = scc[0]
        # Shortest path back to `start` inside the component (breadth first).
        previous = {start: None}
        frontier = [start]
        found = None
        while frontier and found is None:
            nxt = []
            for v in frontier:
                for w in sorted(graph.get(v, {})):
                    if w not in members:
                        continue
                    if w == start:
                        found = v
                        break
                    if w not in previous:
                        previous[w] = v
                        nxt.append(w)
                if found is not None:
                    break
            frontier = nxt
        path = [start]
        v = found
        while v is not None and v != start:
            path.append(v)
            v = previous[v]
        path.append(start)
        cycles.append([path[0]] + list(reversed(path[1:-1])) + [start])
    return cycles


def self_check():
    synthetic = {"a": {"b": "a/x.hpp:1"}, "b": {"c": "b/y.hpp:2"}, "c": {"a": "c/z.hpp:3"}, "d": {"a": "d/w.hpp:4"}}
    cycles = find_cycles(synthetic)
    if cycles != [["a", "b", "c", "a"]]:
        print("FAIL: the detector missed the synthetic cycle a -> b -> c -> a: got %r" % cycles)
        return False
    if find_cycles({"a": {"b": ""}, "b": {"c": ""}, "c": {}}):
        print("FAIL: the detector reported a cycle in the acyclic chain a -> b -> c")
        return False
    layered = {"a": {}, "a/x": {"a": "a/x/p.hpp:1"}, "a/y": {"a": "a/y/q.hpp:1"}}
    if layering_violations(layered, {("a/y", "a/x"): "no"}):
        print("FAIL: the layering check rejected sub-folders that only include their parent")
        return False
    upward = dict(layered, a={"a/x": "a/r.hpp:2"})
    if len(layering_violations(upward, {})) != 1:
        print("FAIL: the layering check missed folder a including its sub-folder a/x")
        return False
    sideways = dict(layered, **{"a/y": {"a": "", "a/x": "a/y/q.hpp:3"}})
    if len(layering_violations(sideways, {("a/y", "a/x"): "no"})) != 1:
        print("FAIL: the layering check missed the forbidden edge a/y -> a/x")
        return False
    return True


def check_library(library, forbidden, minimum):
    root = os.path.join(SOURCE, library)
    graph = folder_graph(root, library)
    if len(graph) < minimum:
        print("FAIL: found only %d folders under %s" % (len(graph), root))
        return False
    cycles = find_cycles(graph)
    for cycle in cycles:
        steps = ["%s -> %s (%s)" % (a, b, graph[a][b]) for a, b in zip(cycle, cycle[1:])]
        print("FAIL: %s folder cycle %s\n  %s" % (library, " -> ".join(cycle), "\n  ".join(steps)))
    for a, b in sorted(forbidden):
        if a not in graph or b not in graph:
            print("FAIL: FORBIDDEN names %s -> %s, but %s is not a %s folder"
                  % (a, b, a if a not in graph else b, library))
            return False
    violations = layering_violations(graph, forbidden)
    for line in violations:
        print("FAIL: " + line)
    if cycles or violations:
        return False
    print("ok: %d %s folders, %d folder-level edges (includes and calls), no cycle, sub-folders layered"
          % (len(graph), library, sum(len(e) for e in graph.values())))
    return True


def main():
    if not self_check():
        return 1
    graph = {"learners": {}, "detect": {}}
    add_call_edges(graph, [("learners", "myolov4_learner", "learners/registry.cpp:9")],
                   {"myolov4_learner": {"detect"}})
    graph["detect"]["learners"] = "detect/myolov4.cpp:6"
    if find_cycles(graph) != [["detect", "learners", "detect"]]:
        print("FAIL: a call through a local declaration does not close the cycle it makes")
        return 1
    if not LOCAL_DECL.match("LearnerInfo myolov4_learner();") or LOCAL_DECL.match("  return f(x);"):
        print("FAIL: the local-declaration pattern")
        return 1
    ok = check_library("libdata", FORBIDDEN, 5)
    ok = check_library("liblearn", LEARN_FORBIDDEN, 8) and ok
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
