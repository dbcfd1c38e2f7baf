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
nothing were kept.  So an entry can make the check cheaper (about a fifth of
a cold ``tr-prove proofs/turn_regression.trp``: the encoding, the query and
the decoding), never make it say "proved" for a theory with no consistent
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
    for directory, subdirs, files in os.walk(_PACKAGE):
        subdirs[:] = sorted(d for d in subdirs if d != "__pycache__")
        for name in sorted(files):
            if name.endswith((".py", ".lark")):
                path = os.path.join(directory, name)
                st = os.stat(path)
                h.update(f"{os.path.relpath(path, _PACKAGE)}\0{st.st_size}\0{st.st_mtime_ns}\0".encode("utf-8"))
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


def entry_key(kt, bound: int, settings: SolverSettings) -> str:
    """The key of the witness of ``kt``'s vacuity check: :func:`_common` and
    every module's path and text."""
    parts = _common(kt, bound, settings)
    for module in kt.theory.modules:
        parts.append(module.path)
        parts.append(module.span.source.text if module.span is not None else "")
    return _digest(parts)


def entry_path(kt, bound: int, settings: SolverSettings) -> str:
    """Where it is kept: one file per theory path, task and settings (not
    text), so an edited theory replaces its entry."""
    return os.path.join(cache_dir(), f"{_PREFIX}{_digest(_common(kt, bound, settings))}.bin")


def kept(kt, bound: int, settings: SolverSettings) -> Optional[tuple[int, LassoTrace]]:
    """The lasso kept for ``kt``'s vacuity check and the ``k`` it was found
    at, or None: no entry, another key, a corrupt file, a payload that is not
    ``(k, LassoTrace)`` with ``1 <= k <= bound``.  Not yet checked: the caller
    gives it to the kernel's rule ``witness``."""
    if not usable(settings):
        return None
    where = entry_path(kt, bound, settings)
    payload = read_pickled(where, FORMAT, entry_key(kt, bound, settings))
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
    where = entry_path(kt, bound, settings)
    write_checked(where, FORMAT, entry_key(kt, bound, settings), payload)
    prune(os.path.dirname(where), _PREFIX, MAX_ENTRIES)
