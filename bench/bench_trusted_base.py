"""The size of the trusted base, measured from the source.

Prints, for the kernel package (``tr_proofs/kernel``):

* the modules it imports, transitively, at top level and inside functions
  (a lazy import is as much a dependency as a top-level one), with the lines
  of each and the total, as a share of the package;
* the longest functions of that base;
* the number of function-level (lazy) imports in the whole package, and those
  that repeat a top-level import of the same module.

    python bench/bench_trusted_base.py [--root tr_proofs] [--top 10]

Nothing is timed: the figures are counts, so they repeat exactly.
"""

from __future__ import annotations

import argparse
import ast
import sys
from pathlib import Path


def module_name(root: Path, path: Path) -> str:
    rel = path.relative_to(root.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def resolve(current: str, is_package: bool, level: int, target: str | None) -> str:
    if level == 0:
        return target or ""
    base = current.split(".")
    if not is_package:
        base = base[:-1]
    if level > 1:
        base = base[: len(base) - (level - 1)]
    return ".".join(base + ([target] if target else []))


class Imports(ast.NodeVisitor):
    """Every import of one module: (target, lazy?)."""

    def __init__(self, current: str, is_package: bool, known: set[str]):
        self.current, self.is_package, self.known = current, is_package, known
        self.depth = 0
        self.found: list[tuple[str, bool, int]] = []

    def _add(self, name: str, line: int) -> None:
        # ``from pkg import module`` names a module; ``from module import name`` a symbol
        while name and name not in self.known:
            name = name.rpartition(".")[0]
        if name:
            self.found.append((name, self.depth > 0, line))

    def visit_FunctionDef(self, node):  # noqa: N802 - ast's naming
        self.depth += 1
        self.generic_visit(node)
        self.depth -= 1

    visit_AsyncFunctionDef = visit_FunctionDef

    def visit_Import(self, node):  # noqa: N802
        for alias in node.names:
            self._add(alias.name, node.lineno)

    def visit_ImportFrom(self, node):  # noqa: N802
        base = resolve(self.current, self.is_package, node.level, node.module)
        for alias in node.names:
            full = f"{base}.{alias.name}" if base else alias.name
            self._add(full if full in self.known else base, node.lineno)

    def visit_If(self, node):  # noqa: N802
        # ``if TYPE_CHECKING:`` imports are not dependencies at run time
        test = node.test
        if isinstance(test, ast.Name) and test.id == "TYPE_CHECKING":
            return
        self.generic_visit(node)


def scan(root: Path):
    files = {module_name(root, p): p for p in sorted(root.rglob("*.py"))}
    known = set(files)
    graph: dict[str, list[tuple[str, bool, int]]] = {}
    trees = {}
    for name, path in files.items():
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        trees[name] = tree
        v = Imports(name, path.name == "__init__.py", known)
        v.visit(tree)
        graph[name] = v.found
    return files, graph, trees


def closure(graph, start: set[str]) -> set[str]:
    seen, todo = set(), list(start)
    while todo:
        m = todo.pop()
        if m in seen:
            continue
        seen.add(m)
        todo.extend(t for t, _, _ in graph.get(m, ()))
        # importing a.b.c runs a/__init__ and a/b/__init__ too
        parts = m.split(".")
        todo.extend(".".join(parts[:k]) for k in range(1, len(parts)) if ".".join(parts[:k]) in graph)
    return seen


def lines(path: Path) -> int:
    return sum(1 for line in path.read_text(encoding="utf-8").splitlines() if line.strip())


def functions(tree: ast.AST, module: str):
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            yield node.end_lineno - node.lineno + 1, f"{module}.{node.name}", node.lineno


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--root", default=str(Path(__file__).resolve().parent.parent / "tr_proofs"))
    ap.add_argument("--top", type=int, default=10)
    args = ap.parse_args(argv)
    root = Path(args.root)
    files, graph, trees = scan(root)
    kernel = {m for m in files if m == "tr_proofs.kernel" or m.startswith("tr_proofs.kernel.")}
    base = closure(graph, kernel)
    total = sum(lines(p) for p in files.values())
    base_lines = sum(lines(files[m]) for m in base)
    kernel_lines = sum(lines(files[m]) for m in kernel)
    print(f"package: {len(files)} modules, {total} non-blank lines")
    print(f"kernel:  {len(kernel)} modules, {kernel_lines} lines")
    print(f"trusted base (kernel + all it imports, transitively): {len(base)} modules, "
          f"{base_lines} lines, {100 * base_lines / total:.0f}% of the package")
    for m in sorted(base, key=lambda m: -lines(files[m])):
        print(f"  {lines(files[m]):6d}  {m}")
    print(f"longest functions of the trusted base (top {args.top}):")
    fns = sorted((f for m in base for f in functions(trees[m], m)), reverse=True)
    for n, name, line in fns[: args.top]:
        print(f"  {n:6d}  {name} (line {line})")
    lazy = [(m, t, line) for m, imps in graph.items() for t, is_lazy, line in imps if is_lazy]
    top = {m: {t for t, is_lazy, _ in imps if not is_lazy} for m, imps in graph.items()}
    repeated = [(m, t, line) for m, t, line in lazy if t in top[m]]
    print(f"lazy (function-level) imports of the package's own modules: {len(lazy)}, "
          f"of which {len(repeated)} repeat a top-level import")
    for m, t, line in repeated:
        print(f"  {files[m].relative_to(root.parent)}:{line}: {t}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
