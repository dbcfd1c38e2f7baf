"""``tr-prove explain FILE.trp [--format text|md|latex|html] [--step]``.

Checks the proof script, then renders each theorem's proof as a numbered
derivation in the paper's notation (β_i ⊨ …, ε′_i ⊨ …, "by (1) and (2)"),
each line with its justification and the assumptions Z3 actually needed; a
cited assumption that was not needed is noted.  ``--step`` walks the
derivation one line at a time on a terminal (Enter for the next line).

Exit status: 0 the proof checks; 1 it does not (the derivation is still shown,
its failed lines marked); 2 bad input.
"""

from __future__ import annotations

from .verify import add_solver_arguments, settings_from

EXIT_OK, EXIT_FAILED = 0, 1


def add_arguments(parser) -> None:
    parser.add_argument("script", metavar="FILE.trp", help="a proof script")
    parser.add_argument("--format", choices=("text", "md", "latex", "html"), default="text",
                        help="Unicode text (default), Markdown, a standalone LaTeX document, or a self-contained HTML page (MathML)")
    parser.add_argument("--output", "-o", metavar="FILE", help="write the derivation to FILE instead of standard output")
    parser.add_argument("--step", action="store_true", help="on a terminal, show one line at a time")
    parser.add_argument("--allow-sorry", action="store_true", help="exit 0 even if the proof has sorry steps")
    add_solver_arguments(parser)


def run(args, out) -> int:
    from ..proof.checker import check_script
    from ..report.explain import Renderer, render_latex, render_markdown, render_text
    from ..files import check_output, write_atomic

    settings = settings_from(args)
    if args.output and not out.json_mode:
        check_output(args.output, [args.script], "--output")
    result = check_script(args.script, settings)
    derivations = Renderer(result, result.definitions).derivations()
    render = {"text": render_text, "md": render_markdown, "latex": render_latex}.get(args.format)
    if render is None:  # --format html: its own module (report/html.py)
        from ..report.html import derivation_page as render
    text = render(derivations, result)
    ok = result.ok(allow_sorry=args.allow_sorry)
    if out.json_mode:
        out.json({"script": result.path, "status": "ok" if ok else "failed", "format": args.format, "document": text,
                  "theorems": [t.to_json() for t in result.theorems]})
    elif args.output:
        check_output(args.output, [args.script, result.theory_path], "--output")
        write_atomic(args.output, text)
        out.print(f"wrote {args.output}")
    elif args.step and out.is_terminal and hasattr(out.stdout, "isatty"):
        _walk(text, out)
    else:
        out.stdout.write(text)
    for d in result.errors:
        out.diagnostic(d)
    return EXIT_OK if ok else EXIT_FAILED


def _walk(text: str, out) -> None:
    """One line at a time: Enter shows the next, ``q`` or Ctrl-D (end of
    input) the rest at once; Ctrl-C stops the walk and the run (exit 130)."""
    import sys

    lines = text.splitlines()
    out.stderr.write("(Enter: next line, q or Ctrl-D: the rest at once, Ctrl-C: stop)\n")
    for k, line in enumerate(lines):
        out.stdout.write(line + "\n")
        out.stdout.flush()
        if line.strip() and k + 1 < len(lines):
            try:
                answer = sys.stdin.readline()
            except KeyboardInterrupt:
                out.stdout.write("\n")
                raise
            if answer == "" or answer.strip().lower() == "q":
                out.stdout.write("\n".join(lines[k + 1:]) + "\n")
                return
