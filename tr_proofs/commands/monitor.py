"""``tr-prove monitor THEORY --log FILE [--format jsonl|csv|rosbag] [--mapping FILE.toml] [--task CALL] [--json] [--html DIR]``.

Checks a logged run against the theory: the program's actions against the
logged ones, and every assumption on the finite trace (docs/monitor.md).

Exit status: 0 no violation (eventualities may be pending: a finite log cannot
refute them); 1 a violation or a difference in the actions; 2 bad input (a
log line that does not read is reported at FILE:LINE:COL).
"""

from __future__ import annotations

import os

from ..diagnostics import InputError
from ..files import check_output, prepare_output_dir, write_atomic

EXIT_OK, EXIT_VIOLATED = 0, 1


def add_arguments(parser) -> None:
    parser.add_argument("theory", metavar="THEORY", help="a theory (.tr) file with the environment and the assumptions")
    parser.add_argument("--log", required=True, metavar="FILE",
                        help="the logged run: JSON Lines (.jsonl), CSV (.csv) or a ROS 1/ROS 2 bag (.bag, or a bag directory)")
    parser.add_argument("--format", choices=("jsonl", "csv", "rosbag"), help="the log's format (default: from the file name)")
    parser.add_argument("--mapping", metavar="FILE.toml",
                        help="for a bag: which topic and field give the percepts, the actions and each environment variable")
    parser.add_argument("--task", metavar="CALL", help="the task call (default: the theory's task)")
    parser.add_argument("--html", metavar="DIR",
                        help="write DIR/index.html, a self-contained page: the table per assumption, the conformance, "
                             "and the run as a timeline (the steps around each violation and pending eventuality) with plots")


def run(args, out) -> int:
    from ..logic.theory import load_theory
    from ..monitor.check import Monitor
    from ..monitor.decode import Decoder
    from ..monitor.formats import open_log
    from ..monitor.report import format_report
    from ..monitor.timeline import Timeline
    from ..report.monitor_html import monitor_page
    from ..runtime.evaluate import check_task
    from ..runtime.solve import Solver
    from ..syntax.parser import parse_term

    index = None
    if args.html:
        prepare_output_dir(args.html, "--html")
        index = os.path.join(args.html, "index.html")
        check_output(index, [args.theory, args.log] + ([args.mapping] if args.mapping else []), "--html")
    theory = load_theory(args.theory)
    task = parse_term(args.task, "--task") if args.task is not None else theory.task
    if task is None:
        raise InputError.at(None, f"{args.theory} has no task", "add a `task CALL` line to the theory, or give --task CALL")
    task = check_task(theory.program, task, Solver(theory.program))
    log = open_log(args.log, list(theory.env), args.format, args.mapping)
    timeline = Timeline() if index is not None else None
    monitor = Monitor(theory, task, Decoder(theory, args.log), timeline)
    result = monitor.run(log)
    if result.steps == 0:
        raise InputError.at(None, f"{args.log} holds no step: there is nothing to check")
    if index is not None:
        rows = {k: monitor.describe(*item) for k, item in timeline.kept.items()}
        write_atomic(index, monitor_page(result.to_json(), rows, timeline))
        if not out.json_mode:
            out.print(f"wrote {index}")
    if out.json_mode:
        out.json(result.to_json())
    else:
        out.print(format_report(result))
    return EXIT_VIOLATED if result.violated else EXIT_OK
