"""The proof cache: verdicts kept between runs, keyed by everything they depend on.

An entry is found only under a key that is the SHA-256 of every input of the
verdict: the text of the theory file and of every file it imports, the text of
the script (the part outside theorems, with its defines, theory line and task;
the theorem itself; every earlier theorem it names, transitively) and of every
script it imports, the solver settings that matter (timeout, seed), the task,
the bound, the encoding version (:attr:`TheoryEncoding.VERSION`), the Z3
version, the tr-proofs version and a hash of tr-proofs' own source.  Editing
any of them gives another key, so the entry is not found and the verdict is
recomputed by the kernel; an entry can only repeat what the kernel returned
for exactly these inputs.  Nothing is cached while ``--smt2`` writes queries.

Two levels:

* per theorem (:class:`~tr_proofs.cache.checking.CachingChecker`): a theorem whose key is stored is
  not re-proved; one whose key is new is checked, together with every earlier
  theorem it names (a cited theorem must be a kernel theorem of this run);
* per run (:func:`replay` / :func:`record`): the output of a whole
  ``check`` or ``obligations`` run, with the list of files it read and their
  hashes; a run whose files all hash as recorded is printed without parsing.

The cache lives in ``$XDG_CACHE_HOME/tr-proofs`` (``~/.cache/tr-proofs``;
``$TR_PROOFS_CACHE_DIR`` overrides it).  Entries are JSON files written to a
temporary file and renamed into place, so two processes never see half an
entry; an entry that does not read as JSON, or was stored under another key,
is ignored (and overwritten by the next run).
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import re
import tempfile
from pathlib import Path
from typing import Iterable, Optional


#: the layout of entries; bumped when it changes
FORMAT = "tr-proofs-cache-1"


def cache_dir() -> Path:
    explicit = os.environ.get("TR_PROOFS_CACHE_DIR")
    if explicit:
        return Path(explicit)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "tr-proofs"


@functools.lru_cache(maxsize=None)
def source_fingerprint() -> str:
    """The tr-proofs version and a hash of every source file of the package
    (a changed encoder or kernel is another program, whatever its version
    says; ``encode/state.py`` holds the encoding version)."""
    from .. import __version__

    h = hashlib.sha256()
    for part in (FORMAT, __version__):
        h.update(part.encode() + b"\0")
    root = Path(__file__).resolve().parent.parent
    for path in sorted(root.rglob("*")):
        if path.suffix in (".py", ".lark") and path.is_file():
            h.update(str(path.relative_to(root)).encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()


@functools.lru_cache(maxsize=None)
def code_fingerprint() -> str:
    """:func:`source_fingerprint`, the encoding version and the version of the Z3 library loaded."""
    from ..encode.state import TheoryEncoding
    from ..solver import z3_version

    h = hashlib.sha256(source_fingerprint().encode())
    for part in (encoding_version(TheoryEncoding), z3_version()):
        h.update(part.encode() + b"\0")
    return h.hexdigest()


def installed_z3() -> Optional[str]:
    """The installed Z3, identified without loading it: its distribution's
    name and version (the ``dist-info`` folder beside it) and the name, size
    and modification time of each of its native libraries.  None when Z3 is
    not installed as a package folder (then no run is replayed)."""
    import importlib.util

    try:
        spec = importlib.util.find_spec("z3")
    except (ImportError, ValueError):
        return None
    if spec is None or not spec.submodule_search_locations:
        return None
    folder = Path(list(spec.submodule_search_locations)[0])
    parts = sorted(p.name for p in folder.parent.glob("z3_solver-*.dist-info"))
    lib = folder / "lib"
    if not parts or not lib.is_dir():
        return None
    for f in sorted(lib.iterdir()):
        st = f.stat()
        parts.append(f"{f.name}:{st.st_size}:{st.st_mtime_ns}")
    return "\n".join(parts)


def encoding_version(encoding_class) -> str:
    return encoding_class.VERSION


def fingerprint(*parts: object) -> str:
    """The key of an entry: the code's fingerprint and ``parts``."""
    h = hashlib.sha256(code_fingerprint().encode())
    h.update(json.dumps(parts, sort_keys=True, ensure_ascii=False, default=str).encode("utf-8"))
    return h.hexdigest()


def file_hash(path: str) -> Optional[str]:
    try:
        with open(path, "rb") as f:
            return hashlib.sha256(f.read()).hexdigest()
    except OSError:
        return None


class ProofCache:
    """Entries under one directory, one JSON file each, named by the key."""

    def __init__(self, directory: Optional[Path] = None):
        self.directory = Path(directory) if directory is not None else cache_dir()
        self.hits = 0
        self.misses = 0

    def _path(self, kind: str, key: str) -> Path:
        return self.directory / kind / key[:2] / f"{key}.json"

    def get(self, kind: str, key: str) -> Optional[dict]:
        try:
            with open(self._path(kind, key), encoding="utf-8") as f:
                entry = json.load(f)
        except (OSError, ValueError, UnicodeDecodeError):
            self.misses += 1
            return None
        if not isinstance(entry, dict) or entry.get("key") != key or entry.get("format") != FORMAT \
                or not isinstance(entry.get("value"), dict):
            self.misses += 1
            return None
        self.hits += 1
        return entry["value"]

    def put(self, kind: str, key: str, value: dict) -> None:
        """Store an entry by a rename over it; a cache that cannot be written
        is skipped (the verdict stands; it is only not kept)."""
        path = self._path(kind, key)
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".tmp-", suffix=".json")
            try:
                with os.fdopen(fd, "w", encoding="utf-8") as f:
                    json.dump({"format": FORMAT, "key": key, "value": value}, f, ensure_ascii=False)
                os.replace(tmp, path)
            except BaseException:
                try:
                    os.unlink(tmp)
                except OSError:
                    pass
                raise
        except OSError:
            pass


def file_state(paths: Iterable[str]) -> list[list]:
    """The absolute path and content hash of each file (sorted, each once).

    The path keeps its symbolic links: a link retargeted at another file is
    read through again, so its new contents give a new hash.  (A real path
    would name the old target, whose hash has not changed.)"""
    return [[p, file_hash(p)] for p in sorted(set(os.path.abspath(p) for p in paths))]


def settings_part(settings) -> dict:
    return {"timeout": settings.timeout, "seed": settings.seed, "minimise": settings.minimise}


def cacheable(settings) -> bool:
    return settings.smt2_dir is None


# ------------------------------------------------------------ per run


def run_key(command: str, options: dict, first_files: Iterable[str]) -> Optional[str]:
    """A run's key, computed without loading Z3 or the parser: the package's
    sources, Z3's distribution version, the options and the files named on
    the command line (the files they led to are checked by their hashes)."""
    z3 = installed_z3()
    if z3 is None:
        return None
    h = hashlib.sha256(source_fingerprint().encode() + b"\0" + z3.encode())
    h.update(json.dumps(["run", command, options, file_state(first_files)], sort_keys=True, ensure_ascii=False).encode())
    return h.hexdigest()


def replay(cache: ProofCache, command: str, options: dict, first_files: Iterable[str], *,
           output: bool = True) -> Optional[dict]:
    """The recorded output of a run with these options, whose files all still
    hash as they did (None otherwise).  With ``output``, also only a run that
    spelled the files on its command line as this one does: its messages
    name the files, and the files they import, as that run spelled them."""
    first_files = list(first_files)
    key = run_key(command, options, first_files)
    value = cache.get("run", key) if key is not None else None
    if value is None:
        return None
    if output and value.get("spelled") != first_files:
        return None
    files = value.get("files")
    if not isinstance(files, list) or any(not isinstance(f, list) or len(f) != 2 or file_hash(f[0]) != f[1] for f in files):
        return None
    if not all(isinstance(value.get(k), str) for k in ("stdout", "stderr")) or not isinstance(value.get("status"), int):
        return None
    return value


def record(cache: ProofCache, command: str, options: dict, first_files: Iterable[str], files: Iterable[str],
           stdout: str, stderr: str, status: int, extra: Optional[dict] = None) -> None:
    """Keep a run's output, with the files it read and their hashes (and ``extra``)."""
    first_files = list(first_files)
    key = run_key(command, options, first_files)
    if key is None:
        return
    cache.put("run", key, dict(extra or {}, files=file_state(files), spelled=first_files, stdout=stdout, stderr=stderr,
                               status=status))


#: the settings of ``check`` and ``obligations`` when no option gives others
#: (their options' defaults; a difference is only a miss)
DEFAULT_SETTINGS = {"timeout": 60.0, "seed": 0, "minimise": True}

#: the note a replayed run adds on standard error
REPLAYED = "tr-prove: every input is as in an earlier run: its verdicts, from the proof cache (--no-cache re-checks)\n"


def check_run_options(allow_sorry: bool, json_mode: bool, script: str, settings: dict) -> dict:
    return {"allow_sorry": allow_sorry, "settings": settings, "json": json_mode, "files": [os.path.realpath(script)]}


def replay_command(argv: list[str], out) -> Optional[int]:
    """``tr-prove check FILE.trp`` (with ``--json``, ``--allow-sorry`` at most)
    whose every input is as in a recorded run: its output, before the command
    line and the checker are loaded.  None when the run must be made."""
    if not argv or argv[0] != "check" or os.environ.get("TR_PROOFS_NO_CACHE"):
        return None
    rest = argv[1:]
    flags = {a for a in rest if a.startswith("-")}
    files = [a for a in rest if not a.startswith("-")]
    if len(files) != 1 or not files[0].endswith(".trp") or not flags <= {"--json", "--allow-sorry"} \
            or len(flags) + 1 != len(rest) or not os.path.isfile(files[0]):
        return None
    options = check_run_options("--allow-sorry" in flags, "--json" in flags, files[0], DEFAULT_SETTINGS)
    try:
        hit = replay(ProofCache(), "check", options, files)
    except Exception:  # the slow path then tells what is wrong
        return None
    if hit is None:
        return None
    out.stdout.write(hit["stdout"])
    out.stderr.write(hit["stderr"])
    if "--json" not in flags:
        out.stderr.write(REPLAYED)
    out.stdout.flush()
    return hit["status"]


def obligation_verdicts(cache: ProofCache, theory: str) -> Optional[list[dict]]:
    """The per-rule verdicts of the newest recorded ``tr-prove obligations
    THEORY`` run with the default task, bound and settings (text or JSON
    output), when every file it read is unchanged."""
    for json_mode in (False, True):
        options = {"task": None, "bound": 20, "progress": False, "settings": DEFAULT_SETTINGS,
                   "json": json_mode, "theory": os.path.realpath(theory)}
        hit = replay(cache, "obligations", options, [theory], output=False)
        if hit is not None and isinstance(hit.get("verdicts"), list):
            return hit["verdicts"]
    return None
