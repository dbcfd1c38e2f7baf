"""Time the front end on the example corpus: parsing, and parsing plus checking.

    .venv/bin/python bench/bench_frontend.py [CORPUS_DIR] [--repeat N]

For each file it prints the wall time to parse it and to load it completely
(parse, build the program model, run the static checks, as ``tr-prove lint``
does), the best of N runs, then the totals.  The grammar is built once before
timing starts (its cost is printed separately), so the figures are per-file
work, not start-up.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
DEFAULT_CORPUS = [HERE.parent.parent / "shared" / "corpus" / "qulog-examples",
                  Path("/work/shared/corpus/qulog-examples")]


def best_of(repeat: int, fn) -> float:
    best = float("inf")
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - start)
    return best


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("corpus", nargs="?", help="directory of .qlg files (default: the shared corpus)")
    parser.add_argument("--repeat", type=int, default=3, help="runs per file; the best is reported")
    args = parser.parse_args(argv)

    corpus = Path(args.corpus) if args.corpus else next((c for c in DEFAULT_CORPUS if c.is_dir()), None)
    if corpus is None or not corpus.is_dir():
        print("no corpus directory found; give one as an argument", file=sys.stderr)
        return 2
    files = sorted(corpus.glob("*.qlg"))

    from tr_proofs.diagnostics import InputError
    from tr_proofs.program.builtins import all_builtins
    from tr_proofs.logic.theory import check_theory_file
    from tr_proofs.syntax.parser import lark_parser, parse_module_file

    start = time.perf_counter()
    lark_parser()
    all_builtins()
    setup = time.perf_counter() - start

    print(f"corpus: {corpus} ({len(files)} files), best of {args.repeat}")
    print(f"grammar and built-ins, once: {setup * 1000:.0f} ms")
    print(f"{'file':<50} {'lines':>6} {'parse ms':>9} {'parse+check ms':>15}  result")
    total_parse = total_check = 0.0
    total_lines = 0
    failures = 0
    for path in files:
        lines = path.read_text(encoding="utf-8", errors="replace").count("\n")
        try:
            t_parse = best_of(args.repeat, lambda: parse_module_file(str(path)))
        except InputError:
            t_parse = float("nan")
        result = check_theory_file(str(path))
        t_check = best_of(args.repeat, lambda: check_theory_file(str(path)))
        status = f"{len(result.errors)} errors, {len(result.warnings)} warnings"
        failures += bool(result.errors)
        total_parse += t_parse
        total_check += t_check
        total_lines += lines
        print(f"{path.name:<50} {lines:>6} {t_parse * 1000:>9.1f} {t_check * 1000:>15.1f}  {status}")
    print(f"{'total':<50} {total_lines:>6} {total_parse * 1000:>9.1f} {total_check * 1000:>15.1f}  "
          f"{failures} file(s) with errors")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
