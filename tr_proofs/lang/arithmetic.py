"""QuLog's arithmetic functions by name: those the runtime computes and those it
refuses, with the reason.

Plain data, so that the parser can name them in a hint without importing the
runtime; :mod:`tr_proofs.runtime.solve` implements exactly
:data:`COMPUTED_FUNCTIONS` (it checks so when it is imported).
"""

from __future__ import annotations

COMPUTED_FUNCTIONS: frozenset[tuple[str, int]] = frozenset({("abs", 1), ("floor", 1), ("ceiling", 1), ("round", 1)})

UNSUPPORTED_FUNCTIONS = {
    name: "its value is not an exact rational"
    for name in ("sqrt", "sin", "cos", "tan", "asin", "acos", "atan", "atan2", "pi", "e")
}
UNSUPPORTED_FUNCTIONS.update({name: "a random value would make runs unrepeatable" for name in ("random_int", "random_num", "random")})
