"""The shape of the code: the longest functions and classes, and any import cycle.

    python tools/code_shape.py [--top 10] [--max-function 80] [--max-class 250] [PACKAGE ...]

Reads the packages' sources with ``ast`` (nothing is imported, so it runs without Blender). Prints the
``--top`` longest functions and classes with their file and line, every one over the limits, and every
cycle among the packages' modules (relative and absolute imports inside the packages, at any depth of the
module, including imports inside functions). Exits 1 if a limit is broken or a cycle exists.
"""

from __future__ import annotations

import argparse
import ast
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def module_name(path: Path) -> str:
    """Dotted module name of ``path`` relative to the repository root (``addon.mocap.bvh``)."""
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def spans(tree: ast.AST, path: Path) -> list[tuple[int, str, str]]:
    """(lines, kind, "file:line name") of every function and class in ``tree``."""
    out = []
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            kind = "class" if isinstance(node, ast.ClassDef) else "function"
            n = node.end_lineno - node.lineno + 1
            out.append((n, kind, f"{path.relative_to(ROOT)}:{node.lineno} {node.name}"))
    return out


def imports(tree: ast.AST, module: str, is_package: bool, known: set[str]) -> set[str]:
    """The modules of ``known`` that ``module`` imports."""
    package = module if is_package else module.rpartition(".")[0]
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            # "from . import bake" imports the module addon.bake; "from .bake import f" imports addon.bake
            names = [f"{target}.{a.name}" if f"{target}.{a.name}" in known else target for a in node.names]
        elif isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        else:
            continue
        out |= {name for name in names if name in known and name != module}
    return out


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Every strongly connected group of more than one module (Tarjan's algorithm)."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph[v]:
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

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("packages", nargs="*", default=["sim_core", "addon"])
    p.add_argument("--top", type=int, default=10)
    p.add_argument("--max-function", type=int, default=80)
    p.add_argument("--max-class", type=int, default=250)
    a = p.parse_args()
    files = sorted(f for pkg in a.packages for f in (ROOT / pkg).rglob("*.py"))
    trees = {f: ast.parse(f.read_text(), str(f)) for f in files}
    known = {module_name(f) for f in files}
    all_spans, graph = [], {}
    for f, tree in trees.items():
        all_spans += spans(tree, f)
        graph[module_name(f)] = imports(tree, module_name(f), f.name == "__init__.py", known)
    bad = False
    for kind, limit in (("function", a.max_function), ("class", a.max_class)):
        ranked = sorted((s for s in all_spans if s[1] == kind), reverse=True)
        print(f"longest {kind}s (limit {limit} lines):")
        for n, _, where in ranked[:a.top]:
            print(f"  {n:4d}  {where}{'  OVER' if n > limit else ''}")
        over = [s for s in ranked[a.top:] if s[0] > limit]
        for n, _, where in over:
            print(f"  {n:4d}  {where}  OVER")
        bad |= any(n > limit for n, _, _ in ranked)
    found = cycles(graph)
    print("import cycles:", "none" if not found else "")
    for group in found:
        print("  " + " <-> ".join(group))
    return 1 if bad or found else 0


if __name__ == "__main__":
    sys.exit(main())
