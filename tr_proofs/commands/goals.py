"""``tr-prove goals FILE.trp:LINE [--json]``.

Checks the proof script and prints the open goal and the hypotheses in force
at LINE, as Lean's infoview shows them: on a step's line, what the step starts
from; between steps, what the step before left.  The library function is
:func:`tr_proofs.proof.goals.goals_at` (the editor integration calls it).

Exit status: 0 (the goal is shown, whether or not the proof checks); 2 bad
input (the script does not parse, the line is past its end).
"""

from __future__ import annotations

from .verify import add_solver_arguments, settings_from

EXIT_OK = 0


def add_arguments(parser) -> None:
    parser.add_argument("location", metavar="FILE.trp:LINE", help="a proof script and a line of it (counting from 1)")
    add_solver_arguments(parser)


def run(args, out) -> int:
    from ..proof.goals import goals_at, parse_location

    path, line = parse_location(args.location)
    answer = goals_at(path, line, settings_from(args))
    if out.json_mode:
        out.json(answer.to_json())
    else:
        out.print(answer.render())
    return EXIT_OK
