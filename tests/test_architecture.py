"""The package's architecture, read from the source with ``ast``.

* **No cycles**: no module imports itself back through others (a lazy,
  function-level import counts as much as a top-level one), and no package
  does either.
* **Data flows down**: every import goes from a layer of docs/code-tour.md to
  the same layer or an earlier one (:data:`LAYERS`).
* **The kernel imports only its allow-list** (:data:`KERNEL_MAY_IMPORT`): the
  meaning of formulas and states, never search, strategies or reports.
* **Theorems are constructed only in the kernel.**
* **Z3 solvers are created only in the solver module.**
* The trusted base's size (the kernel and everything it imports,
  transitively; ``bench/bench_trusted_base.py``) is printed, for
  docs/code-tour.md to quote.

Every check holds with no exception listed.  The last tests write small
package trees to ``tmp_path`` and show that each check fails on a cycle or on
a forbidden import.
"""

from __future__ import annotations

import ast
import functools
import importlib.util
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
ROOT = REPO / "tr_proofs"

_spec = importlib.util.spec_from_file_location("bench_trusted_base", REPO / "bench" / "bench_trusted_base.py")
trusted_base = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(trusted_base)

#: The data-flow order of docs/code-tour.md, first layer first.  A unit is a
#: sub-package (``tr_proofs.encode``) or a top-level module (``tr_proofs.verify``).
LAYERS: tuple[frozenset[str], ...] = (
    frozenset({"diagnostics", "files", "solver", "diskcache"}),  # leaves: messages, output files, Z3 queries, cache files
    frozenset({"lang"}),  # the syntax trees: program and formula AST, printer
    frozenset({"syntax"}),  # text to syntax trees
    frozenset({"program"}),  # the checked program model: symbol tables, types, modes, built-ins
    frozenset({"runtime"}),  # the executable semantics
    frozenset({"logic"}),  # formulas, theories, the reference semantics
    frozenset({"encode"}),  # the Z3 meaning of states and formulas (trusted)
    frozenset({"kernel"}),  # the only code that decides "proved"
    frozenset({"search"}),  # lasso search and decoding (untrusted)
    frozenset({"report", "monitor"}),  # derivations and counterexamples, as text, JSON, files; logged runs checked (untrusted)
    frozenset({"strategies"}),  # which kernel rules to try; the vacuity check
    frozenset({"verify", "obligations", "proof", "cache"}),  # using the kernel; the proof cache
    frozenset({"commands", "cli", "editor"}),  # the command line; the lexers and the language server
)

#: What kernel modules may import directly, besides the kernel itself.
KERNEL_MAY_IMPORT = frozenset({
    "tr_proofs.diagnostics", "tr_proofs.solver",
    "tr_proofs.lang.ast", "tr_proofs.lang.printer",
    "tr_proofs.lang.formula", "tr_proofs.logic.shapes", "tr_proofs.logic.theory", "tr_proofs.logic.semantics",
    "tr_proofs.encode.bmc", "tr_proofs.encode.state", "tr_proofs.encode.liveness", "tr_proofs.encode.parametric",
})

SOLVER_MODULE = "tr_proofs.solver"


# ---------------------------------------------------------------------------
# the checks, on any package root (the project's, or a fixture tree)


def import_graph(root: Path):
    """module -> [(imported module, lazy?, line)], over the package's own modules."""
    files, graph, trees = trusted_base.scan(root)
    return files, graph, trees


def unit(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def layer_of(u: str) -> int:
    for i, layer in enumerate(LAYERS):
        if u in layer:
            return i
    raise AssertionError(f"the unit {u!r} is in no layer of LAYERS: add it where docs/code-tour.md puts it")


def strongly_connected(edges: dict[str, set[str]]) -> list[frozenset[str]]:
    """The cycles of a graph: its strongly connected components of more than one node."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[frozenset[str]] = []
    counter = 0
    for start in sorted(edges):
        if start in index:
            continue
        # iterative Tarjan: (node, iterator over its successors)
        work = [(start, iter(sorted(edges.get(start, ()))))]
        index[start] = low[start] = counter
        counter += 1
        stack.append(start)
        on_stack.add(start)
        while work:
            node, successors = work[-1]
            advanced = False
            for nxt in successors:
                if nxt not in index:
                    index[nxt] = low[nxt] = counter
                    counter += 1
                    stack.append(nxt)
                    on_stack.add(nxt)
                    work.append((nxt, iter(sorted(edges.get(nxt, ())))))
                    advanced = True
                    break
                if nxt in on_stack:
                    low[node] = min(low[node], index[nxt])
            if advanced:
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                comp = set()
                while True:
                    m = stack.pop()
                    on_stack.discard(m)
                    comp.add(m)
                    if m == node:
                        break
                if len(comp) > 1:
                    found.append(frozenset(comp))
    return found


def module_cycles(graph) -> list[frozenset[str]]:
    return strongly_connected({m: {t for t, _, _ in imps if t != m} for m, imps in graph.items()})


def package_cycles(graph) -> list[frozenset[str]]:
    edges: dict[str, set[str]] = {}
    for m, imps in graph.items():
        for t, _, _ in imps:
            if unit(m) and unit(t) and unit(m) != unit(t):
                edges.setdefault(unit(m), set()).add(unit(t))
    return strongly_connected(edges)


def layer_violations(graph) -> dict[tuple[str, str], int]:
    """(importer, imported) -> line, for every import of a later layer."""
    out = {}
    for m, imps in graph.items():
        for t, _, line in imps:
            if unit(m) and unit(t) and layer_of(unit(t)) > layer_of(unit(m)):
                out.setdefault((m, t), line)
    return out


def kernel_imports_outside(graph, allowed: frozenset[str]) -> dict[tuple[str, str], int]:
    out = {}
    for m, imps in graph.items():
        if unit(m) != "kernel":
            continue
        for t, _, line in imps:
            if unit(t) != "kernel" and t not in allowed and unit(t):
                out.setdefault((m, t), line)
    return out


def repeated_lazy_imports(graph) -> dict[tuple[str, str], int]:
    """(importer, imported) -> line, for a function-level import of a module
    that the importer imports at top level too."""
    out = {}
    for m, imps in graph.items():
        top = {t for t, lazy, _ in imps if not lazy}
        for t, lazy, line in imps:
            if lazy and t in top:
                out.setdefault((m, t), line)
    return out


def _calls(tree: ast.AST):
    for node in ast.walk(tree):
        if isinstance(node, ast.Call):
            f = node.func
            name = f.attr if isinstance(f, ast.Attribute) else f.id if isinstance(f, ast.Name) else None
            owner = f.value.id if isinstance(f, ast.Attribute) and isinstance(f.value, ast.Name) else None
            yield name, owner, node.lineno


def theorem_constructions(trees) -> dict[str, list[int]]:
    """Modules outside the kernel that call ``Theorem(...)``."""
    out: dict[str, list[int]] = {}
    for m, tree in trees.items():
        if unit(m) == "kernel":
            continue
        lines = [line for name, _, line in _calls(tree) if name == "Theorem"]
        if lines:
            out[m] = lines
    return out


def solver_sites(trees) -> dict[str, list[int]]:
    """Modules that create a Z3 solver (``z3.Solver(``, ``z3.SolverFor(``, ``z3.SimpleSolver(``)."""
    out: dict[str, list[int]] = {}
    for m, tree in trees.items():
        lines = [line for name, owner, line in _calls(tree)
                 if owner == "z3" and name in ("Solver", "SolverFor", "SimpleSolver", "Optimize")]
        if lines:
            out[m] = lines
    return out


def _must_be_none(found: dict, what: str) -> None:
    problems = [f"{what}: {k} (line {v})" if not isinstance(v, list) else f"{what}: {k} (lines {v})" for k, v in found.items()]
    if problems:
        raise AssertionError("\n".join(problems))


# ---------------------------------------------------------------------------
# the project


@functools.cache
def project():
    """(files, graph, trees) of tr_proofs, read once, when a test first asks
    (not at collection, where every worker would read it)."""
    return import_graph(ROOT)



def test_no_module_imports_itself_back():
    _must_be_none({c: sorted(c) for c in module_cycles(project()[1])}, "an import cycle")


def test_no_package_imports_itself_back():
    _must_be_none({c: sorted(c) for c in package_cycles(project()[1])}, "a package cycle")


def test_every_import_follows_the_data_flow_of_the_code_tour():
    _must_be_none(layer_violations(project()[1]), "an import against the data flow")


def test_the_kernel_imports_only_its_allow_list():
    _must_be_none(kernel_imports_outside(project()[1], KERNEL_MAY_IMPORT), "a kernel import outside the allow-list")


def test_no_function_level_import_repeats_a_top_level_one():
    _must_be_none(repeated_lazy_imports(project()[1]), "a lazy import that repeats a top-level one")


def test_theorems_are_constructed_only_in_the_kernel():
    _must_be_none(theorem_constructions(project()[2]), "a Theorem constructed outside the kernel")


def test_z3_solvers_are_created_only_in_the_solver_module():
    sites = solver_sites(project()[2])
    assert SOLVER_MODULE in sites, "the solver module creates no Z3 solver: has it moved?"
    _must_be_none({m: v for m, v in sites.items() if m != SOLVER_MODULE}, "a Z3 solver created outside the solver module")


def test_the_trusted_base_is_measured_and_holds_no_search(capsys):
    files, graph, _ = project()
    kernel = {m for m in files if unit(m) == "kernel"}
    base = trusted_base.closure(graph, kernel)
    size = sum(trusted_base.lines(files[m]) for m in base)
    total = sum(trusted_base.lines(p) for p in files.values())
    with capsys.disabled():
        print(f"\ntrusted base: {len(base)} modules, {size} lines, {100 * size / total:.0f}% of the package "
              f"(python bench/bench_trusted_base.py lists them)")
    untrusted = sorted(m for m in base if unit(m) in ("search", "verify", "strategies", "obligations", "proof", "report", "commands", "cli"))
    assert not untrusted, f"the kernel reaches untrusted modules: {untrusted}"


# ---------------------------------------------------------------------------
# the checks fail where they should: small package trees in tmp_path


def _tree(tmp_path: Path, modules: dict[str, str]) -> Path:
    root = tmp_path / "tr_proofs"
    for name, text in modules.items():
        path = root.joinpath(*name.split(".")).with_suffix(".py")
        path.parent.mkdir(parents=True, exist_ok=True)
        for parent in [path.parent, *path.parent.parents]:
            if parent == root.parent:
                break
            (parent / "__init__.py").touch()
        path.write_text(text, encoding="utf-8")
    return root


def test_a_lazy_import_that_closes_a_cycle_is_found(tmp_path):
    root = _tree(tmp_path, {
        "program.model": "from . import check\n",
        "program.check": "from . import model\n\ndef f():\n    from .model import g\n",
    })
    _, graph, _ = import_graph(root)
    assert module_cycles(graph) == [frozenset({"tr_proofs.program.model", "tr_proofs.program.check"})]
    assert set(repeated_lazy_imports(graph)) == {("tr_proofs.program.check", "tr_proofs.program.model")}


def test_a_cycle_between_packages_is_found(tmp_path):
    root = _tree(tmp_path, {
        "syntax.parser": "from ..logic import shapes\n",
        "logic.shapes": "X = 1\n",
        "logic.theory": "from ..syntax.parser import parse\n",
    })
    _, graph, _ = import_graph(root)
    assert module_cycles(graph) == []
    assert package_cycles(graph) == [frozenset({"syntax", "logic"})]
    assert set(layer_violations(graph)) == {("tr_proofs.syntax.parser", "tr_proofs.logic.shapes")}


def test_a_kernel_import_of_search_is_forbidden(tmp_path):
    root = _tree(tmp_path, {
        "kernel.rules": "from ..logic import shapes\nfrom ..search.lasso import incremental\n",
        "logic.shapes": "",
        "search.lasso": "",
    })
    _, graph, _ = import_graph(root)
    assert set(kernel_imports_outside(graph, KERNEL_MAY_IMPORT)) == {("tr_proofs.kernel.rules", "tr_proofs.search.lasso")}
    assert set(layer_violations(graph)) == {("tr_proofs.kernel.rules", "tr_proofs.search.lasso")}


def test_a_theorem_or_a_solver_made_outside_their_module_is_found(tmp_path):
    root = _tree(tmp_path, {
        "kernel.theorem": "class Theorem: pass\ndef ok():\n    return Theorem()\n",
        "proof.checker": "from ..kernel.theorem import Theorem\nimport z3\n\ndef forge():\n    return Theorem()\n\ndef ask():\n    return z3.Solver()\n",
    })
    _, _, trees = import_graph(root)
    assert theorem_constructions(trees) == {"tr_proofs.proof.checker": [5]}
    assert solver_sites(trees) == {"tr_proofs.proof.checker": [8]}
