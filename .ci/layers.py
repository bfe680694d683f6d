#!/usr/bin/env python3
"""The library's layering, checked from its `use` lines and paths (ARCHITECTURE.md, "Layers").

1. Each top-level module imports only the modules its row of LOWER allows: no import runs back
   up the layers.
2. No two files import each other, directly or round a circle (a `mod.rs` counts as a file;
   re-exports are followed to the file that defines the item).
3. Inside `src/http/`, each room (ARCHITECTURE.md, "The service") imports only the rooms
   before it in HTTP_ROOMS.
4. Only `http` (and the binary, `main.rs` + `cli/`) names axum, tokio, hyper or tower.

Run from the repository root: `python3 .ci/layers.py` (exit 1 on a violation).
"""
import os
import re
import sys
from collections import defaultdict

SRC = "src"
# What each layer may import (besides itself). Keep in step with ARCHITECTURE.md.
LOWER = {
    "http": {"planner", "continuation", "model", "bvp", "geometry", "scenario", "geo", "render"},
    "render": {"planner", "scenario", "geo", "model", "geometry"},
    "planner": {"continuation", "model", "bvp", "geometry", "scenario", "geo"},
    "continuation": {"model", "bvp"},
    "scenario": {"model", "geo"},
    "model": {"bvp"},
    "geometry": set(),
    "geo": set(),
    "bvp": set(),
    "setting": set(),
}
# The table of the request's settings (plain numbers, no types of the crate): every layer may
# read it.
for allowed in LOWER.values():
    allowed.add("setting")
LOWER["setting"].discard("setting")
# The rooms of `src/http/`, lowest first (a file directly in `src/http/` is its own room).
HTTP_ROOMS = [
    "telemetry", "trace", "jobs", "workers", "webhooks", "store", "error", "config", "state",
    "edge", "api", "server", "http",
]
SERVICE_STACK = re.compile(r"\b(axum|tokio|hyper|tower|tower_http)::")


def library_files(root):
    """module path (tuple) -> file, for the library crate (lib.rs and below; not the binary)."""
    files = {}
    for d, _, names in os.walk(root):
        for f in names:
            if not f.endswith(".rs"):
                continue
            rel = os.path.relpath(os.path.join(d, f), root)[:-3].split(os.sep)
            if rel[0] in ("main", "cli"):
                continue
            if rel[-1] in ("mod", "lib"):
                rel = rel[:-1]
            files[tuple(rel)] = os.path.join(d, f)
    return files


def code_of(path):
    """the file's text without comments and without its `#[cfg(test)]` tail."""
    src = re.sub(r"//[^\n]*", "", open(path, encoding="utf-8").read())
    cut = src.find("#[cfg(test)]")
    return src if cut < 0 else src[:cut]


def absolute(module, segs, files):
    """a path as written in `module` (crate::/super::/self::/child::) made absolute, or None."""
    if segs[0] == "crate":
        return segs[1:]
    if segs[0] in ("self", "super"):
        base = list(module)
        if segs[0] == "self":
            segs = segs[1:]
        while segs and segs[0] == "super":
            base, segs = base[:-1], segs[1:]
        return base + segs
    if tuple(module) + (segs[0],) in files:
        return list(module) + segs
    return None


def reexports(files):
    """module -> {name: absolute path} of its `pub use`s, to follow an item to its file."""
    out = defaultdict(dict)
    for module, path in files.items():
        for m in re.finditer(r"\bpub(?:\([\w ]+\))?\s+use\s+([^;]+);", code_of(path), re.S):
            text = m.group(1).strip()
            braced = re.match(r"([\w:]+)::\{(.*)\}\s*$", text, re.S)
            if braced:
                items = [(braced.group(1), x.strip()) for x in braced.group(2).split(",")]
            elif "::" in text:
                items = [tuple(text.rsplit("::", 1))]
            else:
                items = []
            for base, item in items:
                if not item or "{" in item:
                    continue
                original, _, alias = item.partition(" as ")
                target = absolute(module, base.split("::") + [original.strip()], files)
                if target is not None:
                    out[module][(alias or original).strip()] = target
    return out


def defining_file(path, files, reexp, depth=0):
    """the file that defines `path`: its longest prefix naming a file, through re-exports."""
    for n in range(len(path), -1, -1):
        module = tuple(path[:n])
        if module in files:
            if n < len(path) and depth < 10 and path[n] in reexp[module]:
                rest = reexp[module][path[n]] + path[n + 1 :]
                return defining_file(rest, files, reexp, depth + 1)
            return module
    return None


def references(module, src, files):
    """every crate path `module` names at top level (`use` lines and inline paths)."""
    refs = []
    for m in re.finditer(r"^[ \t]*(?:pub(?:\([\w ]+\))?\s+)?use\s+([^;]+);", src, re.S | re.M):
        if m.group(0)[0].isspace():
            continue  # a `use` inside an inline module or a function: local to it
        text = m.group(1).strip()
        braced = re.match(r"([\w:]+)::\{(.*)\}\s*$", text, re.S)
        if braced:
            for item in re.split(r",(?![^{]*\})", braced.group(2)):
                if item.strip():
                    refs.append(braced.group(1) + "::" + re.split(r"\s|::\{", item.strip())[0])
        else:
            refs.append(text)
    for m in re.finditer(r"(?<![:\w])(\w+)::(\w+)", src):
        if tuple(module) + (m.group(1),) in files:
            refs.append(m.group(1) + "::" + m.group(2))
    for m in re.finditer(r"\b(crate|super|self)((?:::\w+)+)(::\{)?", src):
        line = src[src.rfind("\n", 0, m.start()) + 1 : m.start() + 1]
        if not m.group(3) and not re.match(r"\s*(pub(\([\w ]+\))?\s+)?use\s", line):
            refs.append(m.group(1) + m.group(2))
    return refs


def import_graph(files):
    reexp = reexports(files)
    edges = defaultdict(set)
    for module, path in files.items():
        for ref in references(module, code_of(path), files):
            segs = absolute(module, ref.split("::"), files)
            if segs is None:
                continue
            target = defining_file([s for s in segs if s != "self"], files, reexp)
            if target is not None and target != module:
                edges[module].add(target)
    return edges


def circles(nodes, edges):
    """strongly connected components of more than one file (Tarjan, iterative)."""
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]
    for root in nodes:
        if root in index:
            continue
        work = [(root, iter(sorted(edges[root])))]
        index[root] = low[root] = counter[0]
        counter[0] += 1
        stack.append(root)
        on.add(root)
        while work:
            v, it = work[-1]
            w = next(it, None)
            if w is not None:
                if w not in index:
                    index[w] = low[w] = counter[0]
                    counter[0] += 1
                    stack.append(w)
                    on.add(w)
                    work.append((w, iter(sorted(edges[w]))))
                elif w in on:
                    low[v] = min(low[v], index[w])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[v])
            if low[v] == index[v]:
                comp = []
                while True:
                    w = stack.pop()
                    on.discard(w)
                    comp.append(w)
                    if w == v:
                        break
                if len(comp) > 1:
                    out.append(sorted("/".join(x) or "lib" for x in comp))
    return out


def http_rooms(files, edges):
    """an error for each import of `src/http/` that runs from a room to a later one."""
    room = lambda m: m[1] if len(m) > 1 else "http"
    errors = []
    for a in sorted(m for m in files if m[:1] == ("http",)):
        if room(a) not in HTTP_ROOMS:
            errors.append(f"room: http/{room(a)} is not in HTTP_ROOMS")
            continue
        for b in sorted(edges[a]):
            if b[:1] == ("http",) and room(b) in HTTP_ROOMS:
                if HTTP_ROOMS.index(room(b)) > HTTP_ROOMS.index(room(a)):
                    errors.append(f"room: {'/'.join(a)} imports {'/'.join(b)} (a later room)")
    return errors


def main():
    files = library_files(SRC)
    edges = import_graph(files)
    errors = []
    for a, targets in sorted(edges.items()):
        for b in sorted(targets):
            la, lb = (a[:1] or ("lib",))[0], (b[:1] or ("lib",))[0]
            if la != lb and la != "lib" and lb not in LOWER.get(la, set()):
                errors.append(f"layer: {'/'.join(a)} imports {'/'.join(b)} ({la} may not see {lb})")
    for comp in circles(sorted(files), edges):
        errors.append(f"circle of {len(comp)} files: {' '.join(comp)}")
    errors.extend(http_rooms(files, edges))
    for module, path in sorted(files.items()):
        if module[:1] != ("http",) and SERVICE_STACK.search(code_of(path)):
            errors.append(f"service stack below http: {path}")
    for e in errors:
        print(e, file=sys.stderr)
    print(f"layers: {len(files)} files, {sum(map(len, edges.values()))} imports, {len(errors)} violations")
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
