"""``tr-prove lsp``: the language server for editors, on standard input and output.

Diagnostics (lint for ``.tr``/``.qlg``, the check for ``.trp``), hover (the
goal at a proof line, a name's declaration), go to definition and document
symbols; see docs/editors.md for VS Code, Neovim and Emacs.  Needs the
``lsp`` extra (``pip install 'tr-proofs[lsp]'``: pygls and lsprotocol).

Theorems are kept in the proof cache (``~/.cache/tr-proofs``) between edits
and sessions; with ``--no-cache`` (or ``TR_PROOFS_NO_CACHE``) in a private
directory removed when the server exits.
"""

from __future__ import annotations

import os

from ..diagnostics import InputError

EXIT_OK = 0


def add_arguments(parser) -> None:
    parser.add_argument("--stdio", action="store_true", help="talk the protocol on standard input and output (the default and only transport)")
    parser.add_argument("--no-cache", action="store_true",
                        help="keep proved theorems only for this session, not in the proof cache (~/.cache/tr-proofs)")


def run(args, out) -> int:
    try:
        from ..editor.server import serve
    except ModuleNotFoundError as exc:
        if exc.name and exc.name.split(".")[0] in ("pygls", "lsprotocol"):
            raise InputError.at(None, f"tr-prove lsp needs {exc.name.split('.')[0]}: pip install 'tr-proofs[lsp]'") from None
        raise
    from ..cache import cache_dir

    private = args.no_cache or bool(os.environ.get("TR_PROOFS_NO_CACHE"))
    serve(None if private else str(cache_dir()))
    # the protocol closed standard output at exit: nothing more is written there
    import io

    out.stdout.stream = io.StringIO()
    return EXIT_OK
