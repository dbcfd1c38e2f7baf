"""Which reader a log needs: by ``--format`` or by the file's name."""

from __future__ import annotations

import os
from typing import Optional, Sequence

from ..diagnostics import Diagnostic, InputError
from .log import CsvLog, JsonLinesLog
from .rosbag import BagLog


def open_log(path: str, env_names: Sequence[str], log_format: Optional[str] = None, mapping: Optional[str] = None):
    """The reader for ``path``: by ``log_format`` (``jsonl``, ``csv``,
    ``rosbag``) or by the file's name (a directory or ``.bag``/``.mcap``/
    ``.db3`` is a bag, which needs ``mapping``)."""
    fmt = log_format or _guess_format(path)
    if mapping is not None and fmt in ("jsonl", "csv"):
        raise InputError(Diagnostic("error", f"--mapping is for ROS bags; {path} is read as {fmt.upper() if fmt == 'csv' else 'JSON Lines'}",
                                    None, "leave --mapping out, or give --format rosbag"))
    if fmt == "jsonl":
        return JsonLinesLog(path, env_names)
    if fmt == "csv":
        return CsvLog(path, env_names)
    if fmt == "rosbag":
        if mapping is None:
            raise InputError(Diagnostic("error", f"{path} is a ROS bag: it needs a mapping file (--mapping FILE.toml) "
                                        "naming the topic and field of the percepts and of each environment variable"))
        return BagLog(path, env_names, mapping)
    if not os.path.exists(path):
        raise InputError(Diagnostic("error", f"cannot read {path}: no such file"))
    raise InputError(Diagnostic("error", f"cannot tell the format of {path}", None,
                                "name it .jsonl or .csv, or give --format jsonl|csv|rosbag"))


def _guess_format(path: str) -> Optional[str]:
    lower = path.lower()
    if lower.endswith((".jsonl", ".ndjson", ".json")):
        return "jsonl"
    if lower.endswith(".csv"):
        return "csv"
    if lower.endswith((".bag", ".mcap", ".db3")) or os.path.isdir(path):
        return "rosbag"
    return None
