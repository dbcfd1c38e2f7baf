"""How much the differential tests compare: generated cases, belief stores,
lassos, and the encoder's constructs the generator covers.

    python bench/bench_differential.py [--cases 100] [--seed 0] [--all] [--lassos 20]

Draws ``--cases`` theories (with a fixed seed) from tests/encode/finite_theories.py,
by default without the parts that find open issue-9 bugs (KNOWN_BUGS; ``--all``
keeps them, and then disagreements are expected and listed), and for each:

* one step, on every ordered belief store of its small universe, the encoding
  against the runtime (tests/encode/lasso_oracle.compare_one_step): active
  rules, do facts, where the run stops;
* ``verify`` of one generated property at bound 2 against brute force over
  the lassos of 1 and 2 states judged by the reference semantics (when there
  are at most ``--lassos`` thousand of them).

Prints the counts, the refusals ("not encoded", by construct), every
disagreement, and the coverage: node kinds and built-in names the encoder
handles, and how many of them the drawn cases contain.
"""

from __future__ import annotations

import argparse
import collections
import sys
import time
from pathlib import Path

TESTS = Path(__file__).resolve().parent.parent / "tests" / "encode"
sys.path.insert(0, str(TESTS))

from encoder_coverage import NOT_DRAWN, case_trees, drawn_constructs, encoder_constructs, sample_cases  # noqa: E402
from finite_theories import KNOWN_BUGS  # noqa: E402
from lasso_oracle import StateSpace, compare_one_step  # noqa: E402
from tr_proofs.diagnostics import UnsupportedError  # noqa: E402
from tr_proofs.encode.state import TheoryEncoding  # noqa: E402
from tr_proofs.logic.resolve import resolve_property  # noqa: E402
from tr_proofs.logic.theory import theory_from_modules  # noqa: E402
from tr_proofs.syntax.parser import parse_formula, parse_theory_text  # noqa: E402
from tr_proofs.verify import verify_property  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=100)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--all", action="store_true", help="keep the generator's parts that find open bugs")
    ap.add_argument("--lassos", type=int, default=20, help="brute force only up to this many thousand lassos")
    args = ap.parse_args()

    start = time.perf_counter()
    cases = sample_cases(args.cases, args.seed, frozenset() if args.all else frozenset(KNOWN_BUGS))
    counts = collections.Counter()
    refused = collections.Counter()
    problems: list[tuple[str, str]] = []
    for spec, prop_text in cases:
        counts["cases"] += 1
        theory = theory_from_modules("<generated>", [parse_theory_text(spec.text, "<generated>")])
        prop = resolve_property(theory, parse_formula(prop_text, "<property>"))
        try:
            enc = TheoryEncoding(theory)
            enc.state(0)
        except UnsupportedError as exc:
            refused[str(exc).splitlines()[0][:90]] += 1
            continue
        counts["encoded"] += 1
        space = StateSpace(theory)
        one = compare_one_step(space, enc)
        counts["stores compared"] += one.stores
        counts["stores on which the run stops"] += one.raising
        counts["stores not represented"] += one.unrepresented
        problems += [(spec.text, p) for p in one.problems[:3]]
        try:
            r = verify_property(theory, prop, bound=2)
        except UnsupportedError as exc:
            refused[str(exc).splitlines()[0][:90]] += 1
            continue
        counts[f"verify: {r.status}"] += 1
        feasible = [k for k in (1, 2) if space.count_lassos(k) <= args.lassos * 1000]
        if r.status == "proved":
            for k in feasible:
                counts["lassos compared"] += space.count_lassos(k)
                witness = space.violating_lasso(prop, k)
                if witness is not None:
                    problems.append((spec.text, f"verify proves {prop_text}, but a consistent lasso violates it: {witness}"))

    kinds, names = encoder_constructs()
    # coverage: the cases compared, and the parts held back (KNOWN_BUGS) drawn too
    drawn_kinds, drawn_names = drawn_constructs(case_trees(cases if args.all else cases + sample_cases(args.cases, args.seed)))
    seconds = time.perf_counter() - start
    print(f"generated cases: {len(cases)} (seed {args.seed}{', every part' if args.all else ''})")
    for key in sorted(counts):
        print(f"  {key}: {counts[key]}")
    for what, n in refused.most_common():
        print(f"  refused ({n}): {what}")
    covered_kinds, covered_names = kinds & drawn_kinds, names & drawn_names
    print(f"constructs covered: {len(covered_kinds) + len(covered_names)} of {len(kinds) + len(names)} "
          f"(node kinds {len(covered_kinds)} of {len(kinds)}, built-in names {len(covered_names)} of {len(names)})")
    for k in sorted(kinds - drawn_kinds):
        print(f"  not drawn: node kind {k}" + (f" ({NOT_DRAWN[k]})" if k in NOT_DRAWN else ""))
    for n in sorted(names - drawn_names):
        print(f"  not drawn: built-in {n}")
    print(f"disagreements: {len(problems)}")
    for text, p in problems[:20]:
        print("  " + p)
    print(f"seconds: {seconds:.1f}")
    return 1 if problems and not args.all else 0


if __name__ == "__main__":
    raise SystemExit(main())
