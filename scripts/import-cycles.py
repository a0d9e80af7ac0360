#!/usr/bin/env python3
"""Refuses an import circle between the modules of a crate (ARCHITECTURE.md, dependency rules).

For each crate under crates/, every `.rs` file under src/ is a module (`mod.rs`, `lib.rs` and
`main.rs` name their folder). A module imports another where its code (tests and comments
left out) names `crate::<module>…`, `crate::{<module>, …}`, `super::<module>`,
`super::{<module>, …}`, an item of its parent (`super::<item>`), or a child of its own
(`<child>::…`, which is how a parent uses its children); a path into a module's child counts as
an import of the child. Any strongly connected group of two or more modules is
printed and the script exits 1.

    python3 scripts/import-cycles.py            # every crate
    python3 scripts/import-cycles.py crates/vap-app
"""

import os
import re
import sys


def modules(src):
    """Module path → its code (comments and the test module left out)."""
    out = {}
    for folder, _, files in os.walk(src):
        for f in files:
            if not f.endswith(".rs"):
                continue
            path = os.path.join(folder, f)
            parts = os.path.relpath(path, src)[:-3].split(os.sep)
            if parts[-1] in ("mod", "lib", "main"):
                parts = parts[:-1]
            with open(path, encoding="utf-8") as fh:
                code = fh.read().split("#[cfg(test)]")[0]
            code = "\n".join(l for l in code.split("\n") if not l.strip().startswith("//"))
            out["::".join(parts)] = code
    return out


def imports(mods):
    names = set(mods)

    def resolve(path):
        segs = path.split("::")
        for k in range(len(segs), 0, -1):
            cand = "::".join(segs[:k])
            if cand in names:
                return cand
        return None

    edges = {m: set() for m in names}
    for m, code in mods.items():
        parent = "::".join(m.split("::")[:-1])
        found = [resolve(p) for p in re.findall(r"\bcrate::([a-z_][a-z_0-9]*(?:::[a-z_][a-z_0-9]*)*)", code)]
        for group in re.findall(r"\bcrate::\{([^}]*)\}", code):
            found += [resolve(n) for n in re.findall(r"\b([a-z_][a-z_0-9]*)\b", group)]
        supers = re.findall(r"\bsuper::([a-z_][a-z_0-9]*)", code)
        for group in re.findall(r"\bsuper::\{([^}]*)\}", code):
            supers += re.findall(r"\b([a-z_][a-z_0-9]*)\b", group)
        for n in supers:
            cand = f"{parent}::{n}" if parent else n
            if cand in names:
                found.append(cand)
            elif re.search(rf"\b(fn|struct|enum|type|trait|const|static)\s+{n}\b", code):
                # An inline module of this file naming an item of the file itself.
                continue
            else:
                found.append(parent if parent in names else None)
        # Paths relative to this module: `child::item` for a child module of its own.
        prefix = f"{m}::" if m else ""
        for n in re.findall(r"(?<![:\w])([a-z_][a-z_0-9]*)::", code):
            if prefix + n in names:
                found.append(prefix + n)
        for t in found:
            if t is not None and t != m:
                edges[m].add(t)
    return edges


def cycles(edges):
    """Strongly connected groups of two or more modules (Tarjan)."""
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(edges[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            group = []
            while True:
                w = stack.pop()
                on.discard(w)
                group.append(w)
                if w == v:
                    break
            if len(group) > 1:
                out.append(sorted(group))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return out


def main():
    root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
    crates = sys.argv[1:] or sorted(
        os.path.join(root, "crates", c) for c in os.listdir(os.path.join(root, "crates"))
    )
    bad = False
    for crate in crates:
        src = os.path.join(crate, "src")
        if not os.path.isdir(src):
            continue
        edges = imports(modules(src))
        for group in cycles(edges):
            bad = True
            print(f"import-cycles: {os.path.basename(crate)}: these modules import each other:")
            for m in group:
                print(f"  {m or 'crate'} -> {', '.join(sorted(t for t in edges[m] if t in group))}")
    if bad:
        sys.exit(1)
    print(f"import-cycles: no import circle in {len(crates)} crates")


if __name__ == "__main__":
    main()
