"""The vacuity check's witness lasso kept on disk: the search is skipped, the check is not.

The vacuity obligation (:func:`tr_proofs.strategies.vacuity`) is proved by a
*witness*: a consistent lasso, found by Z3 over the bounded encoding (the
theory's encoding is built, a lasso query of 1, 2, ... states encoded and
solved, the model decoded), then re-checked by the kernel's rule
``witness`` against the reference semantics, which trusts no solver::

      τ is a consistent lasso of T, C   (reference semantics)
    ──────────────────────────────────────────────────────────  witness
                  T, C ⊢ ∃τ. τ is a trace of T, C

Only the search is worth keeping: this module stores the lasso the search
found (and its number of states, which the verdict's method names), and
:func:`~tr_proofs.strategies.vacuity` hands a kept lasso to the same kernel
rule first.  A lasso the kernel accepts is a proof whoever proposed it; one
it rejects (a stale or tampered entry) is dropped and the search runs as if
nothing were kept.  So an entry can make the check cheaper (a tenth of the
CPU time of a cold ``tr-prove proofs/turn_regression.trp``: the encoding,
the query and the decoding; ``bench/bench_startup.py``), never make it say "proved" for a theory with no consistent
trace.  It is not a verdict cache: the kernel checks the witness in every
process, and ``TR_PROOFS_NO_CACHE`` (which turns the proof cache off) leaves
this on, as it leaves the kept syntax trees.

An entry is found only under the SHA-256 of everything the search depends on,
so that a kept lasso is the one the search would give again (same number of
states, so the same report): the text and path of every file of the theory,
the task, the formulas the kernel theory encodes, the bound, the solver's
timeout and seed, the Z3 version, Python's, and the state of tr-proofs' own
code (the path, size and modification time of each of its source files: a
changed encoder or decoder misses).  Files use :mod:`tr_proofs.diskcache`'s
layout (format, key and checksum re-checked before the payload is unpickled;
owner checked; written atomically); an entry is one per theory path, task
and settings, so an edited theory replaces its entry, and at most
:data:`MAX_ENTRIES` are kept.  Nothing is kept or read while ``--smt2``
asks for the queries to be written.
"""

from __future__ import annotations

import functools
import hashlib
import os
import pickle
import sys
from typing import Optional

from ..diskcache import cache_dir, prune, read_pickled, write_checked
from ..lang.printer import print_formula, print_term
from ..logic.semantics import LassoTrace
from ..solver import SolverSettings, z3_version

#: bump when the payload's layout changes
FORMAT = b"tr-proofs-witness 1"

#: the most entries kept; past it the least recently used are removed
MAX_ENTRIES = 64

_PREFIX = "witness-"
_PACKAGE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@functools.lru_cache(maxsize=None)
def code_state() -> str:
    """The SHA-256 of the path, size and modification time of every ``.py``
    and ``.lark`` file of the package (read once per process; a stat each,
    not a read: the entry is re-checked by the kernel whatever this says)."""
    h = hashlib.sha256()

    def walk(directory: str, rel: str) -> None:
        with os.scandir(directory) as it:
            entries = sorted(it, key=lambda e: e.name)
        for e in entries:
            if e.is_dir(follow_symlinks=False):
                if e.name != "__pycache__":
                    walk(e.path, rel + e.name + "/")
            elif e.name.endswith((".py", ".lark")):
                st = e.stat()
                h.update(f"{rel}{e.name}\0{st.st_size}\0{st.st_mtime_ns}\0".encode("utf-8"))

    walk(_PACKAGE, "")
    return h.hexdigest()


def usable(settings: SolverSettings) -> bool:
    """Whether entries are read and written under ``settings``: not while
    ``--smt2`` writes every query (a skipped search would write none)."""
    return settings.smt2_dir is None


def _digest(parts) -> str:
    h = hashlib.sha256()
    for part in parts:
        h.update(part.encode("utf-8", errors="surrogatepass"))
        h.update(b"\0")
    return h.hexdigest()


def _common(kt, bound: int, settings: SolverSettings) -> list[str]:
    parts = [FORMAT.decode(), code_state(), z3_version(), sys.version, os.path.abspath(kt.theory.path),
             print_term(kt.task), str(bound), repr(settings.timeout), repr(settings.seed)]
    parts.extend(print_formula(f) for f in kt.formulas)
    return parts


def entry(kt, bound: int, settings: SolverSettings) -> tuple[str, str]:
    """Where the witness of ``kt``'s vacuity check is kept, and its key.  The
    file is named by :func:`_common` alone (one per theory path, task and
    settings, not text, so an edited theory replaces its entry); the key adds
    every module's path and text."""
    parts = _common(kt, bound, settings)
    where = os.path.join(cache_dir(), f"{_PREFIX}{_digest(parts)}.bin")
    for module in kt.theory.modules:
        parts.append(module.path)
        parts.append(module.span.source.text if module.span is not None else "")
    return where, _digest(parts)


def kept(kt, bound: int, settings: SolverSettings) -> Optional[tuple[int, LassoTrace]]:
    """The lasso kept for ``kt``'s vacuity check and the ``k`` it was found
    at, or None: no entry, another key, a corrupt file, a payload that is not
    ``(k, LassoTrace)`` with ``1 <= k <= bound``.  Not yet checked: the caller
    gives it to the kernel's rule ``witness``."""
    if not usable(settings):
        return None
    where, key = entry(kt, bound, settings)
    payload = read_pickled(where, FORMAT, key)
    if not (isinstance(payload, tuple) and len(payload) == 2):
        return None
    k, trace = payload
    if type(k) is not int or not 1 <= k <= bound or type(trace) is not LassoTrace:
        return None
    try:
        os.utime(where)  # recently used: kept when older entries are removed
    except OSError:
        pass
    return k, trace


def keep(kt, bound: int, settings: SolverSettings, k: int, trace: LassoTrace) -> None:
    """Keep the lasso the search found at ``k`` (one the kernel accepted)."""
    if not usable(settings):
        return
    try:
        payload = pickle.dumps((k, trace), protocol=pickle.HIGHEST_PROTOCOL)
    except Exception:  # a value that does not pickle: nothing kept, the search runs next time
        return
    where, key = entry(kt, bound, settings)
    write_checked(where, FORMAT, key, payload)
    prune(os.path.dirname(where), _PREFIX, MAX_ENTRIES)
