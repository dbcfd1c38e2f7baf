"""``tr-prove obligations --graph FILE.svg|FILE.dot --html DIR``: the outputs
checked before any work and written, each complete or not at all, after it.

``--graph FILE.svg`` needs Graphviz's ``dot``; without it (or when it fails)
``FILE.dot`` is written beside and a warning says how to render it.  ``--html DIR`` writes
``DIR/index.html`` (the picture inline when ``dot`` is there, its DOT text
otherwise).
"""

from __future__ import annotations

import os

from ..diagnostics import Diagnostic, InputError
from ..files import OutputError, check_output, prepare_output_dir, write_atomic
from . import graph
from .html import report_page

GRAPH_SUFFIXES = (".svg", ".dot")


def _dot_path(path: str) -> str:
    return os.path.splitext(path)[0] + ".dot"


def _index(directory: str) -> str:
    return os.path.join(directory, "index.html")


def check_picture_outputs(args) -> None:
    inputs = [args.theory]
    if args.graph:
        suffix = os.path.splitext(args.graph)[1].lower()
        if suffix not in GRAPH_SUFFIXES:
            raise InputError(Diagnostic("error", f"--graph {args.graph}: the file name must end in .svg or .dot",
                                        hint="FILE.svg is drawn by Graphviz's dot; FILE.dot is the graph's text"))
        check_output(args.graph, inputs, "--graph")
        if suffix == ".svg":  # written instead when dot is missing or fails
            check_output(_dot_path(args.graph), inputs, "--graph")
    if args.html:
        if args.graph and os.path.isdir(args.html) and os.path.abspath(args.graph) == os.path.abspath(_index(args.html)):
            raise OutputError(Diagnostic("error", f"--graph {args.graph}: is the page --html writes"))
        prepare_output_dir(args.html, "--html")
        check_output(_index(args.html), inputs, "--html")


def _say(out, text: str) -> None:
    if out.json_mode:
        out.diagnostic(Diagnostic("note", text))
    else:
        out.print(text)


def write_pictures(args, found, task, document: dict, out) -> None:
    """Write what ``--graph`` and ``--html`` ask for; ``found`` is the program
    survey (the call instances and their rules)."""
    picture = graph.build_picture(found, task, document["obligations"])
    dot_text = graph.to_dot(picture)
    svg, why = None, "Graphviz's dot is not installed"
    wants_svg = args.html or not args.graph.lower().endswith(".dot")
    if wants_svg and graph.dot_program() is not None:
        try:
            svg = graph.render_svg(dot_text)
        except graph.DotFailed as exc:
            # the obligations are done: keep the report and the DOT text rather than lose them
            why = str(exc)
    if args.graph:
        if args.graph.lower().endswith(".dot"):
            write_atomic(args.graph, dot_text)
            _say(out, f"wrote {args.graph} (render it with: dot -Tsvg {args.graph} -o {os.path.splitext(args.graph)[0]}.svg)")
        elif svg is not None:
            write_atomic(args.graph, svg)
            _say(out, f"wrote {args.graph}")
        else:
            dot_file = _dot_path(args.graph)
            write_atomic(dot_file, dot_text)
            out.diagnostic(Diagnostic("warning", f"{why}, so {args.graph} is not drawn; wrote {dot_file}",
                                      hint=f"install graphviz (apt-get install graphviz), then: dot -Tsvg {dot_file} -o {args.graph}"))
    if args.html:
        note = "" if svg is not None else f"{why}, so the picture is not drawn; its DOT text follows (render it with dot -Tsvg)."
        page = report_page(document, graph.inline_svg(svg) if svg is not None else None, dot_text, note)
        write_atomic(_index(args.html), page)
        _say(out, f"wrote {_index(args.html)}")
