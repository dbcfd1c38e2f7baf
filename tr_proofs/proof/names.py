"""Near names, for "did you mean" hints on failed steps and bad input.

A name is near another when few single-character edits (insertions,
deletions, substitutions, and swaps of two neighbours) turn one into the other:

    >>> edit_distance("seess", "sees")
    1
    >>> did_you_mean("get_close_too", ["get_close_to", "approach_until"])
    'get_close_to'
    >>> did_you_mean("zzz", ["sees", "front"]) is None
    True
"""

from __future__ import annotations

from typing import Iterable, Optional

from ..diagnostics import Source, Span


def edit_distance(a: str, b: str) -> int:
    """The optimal string alignment distance between a and b."""
    prev2: list[int] = []
    prev = list(range(len(b) + 1))
    for i in range(1, len(a) + 1):
        row = [i] + [0] * len(b)
        for j in range(1, len(b) + 1):
            cost = 0 if a[i - 1] == b[j - 1] else 1
            row[j] = min(prev[j] + 1, row[j - 1] + 1, prev[j - 1] + cost)
            if i > 1 and j > 1 and a[i - 1] == b[j - 2] and a[i - 2] == b[j - 1]:
                row[j] = min(row[j], prev2[j - 2] + 1)
        prev2, prev = prev, row
    return prev[len(b)]


def did_you_mean(word: str, candidates: Iterable[str]) -> Optional[str]:
    """The nearest candidate within a third of the word's length (at least
    one edit, at most three), the first of equals; None when none is near."""
    limit = max(1, min(3, len(word.strip("()")) // 3))
    best: Optional[tuple[int, str]] = None
    for c in dict.fromkeys(candidates):
        if c == word:
            continue
        d = edit_distance(word, c)
        if d <= limit and (best is None or d < best[0]):
            best = (d, c)
    return best[1] if best else None


def hint_for(word: str, candidates: Iterable[str], what: str = "") -> Optional[str]:
    near = did_you_mean(word, candidates)
    if near is None:
        return None
    return f"did you mean {near}?" + (f" ({what})" if what else "")


def token_span(source: Source, span: Optional[Span], token: str, after: int = 0) -> Optional[Span]:
    """The span of ``token`` as written in the step at ``span`` (searched from
    the step's start on its lines, skipping ``after`` earlier occurrences), or
    None.  A name matches whole, not inside a longer name."""
    if span is None:
        return None
    lines = source.text.splitlines()
    skip = after
    for number in range(span.line, min(span.end_line, len(lines)) + 1):
        text = lines[number - 1]
        start = span.column - 1 if number == span.line else 0
        at = text.find(token, start)
        while at >= 0:
            before = text[at - 1] if at > 0 else " "
            end = at + len(token)
            following = text[end] if end < len(text) else " "
            whole = not (token[0].isalnum() and (before.isalnum() or before == "_")) and \
                not (token[-1].isalnum() and (following.isalnum() or following in "_'"))
            if whole:
                if skip == 0:
                    return Span(source, number, at + 1, number, end + 1)
                skip -= 1
            at = text.find(token, at + 1)
    return None
