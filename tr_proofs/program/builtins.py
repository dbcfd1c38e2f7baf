"""The QuLog built-ins a TeleoR program may use without declaring them.

QuLog gives its built-in relations, functions and actions moded types, like a
program's own declarations; a built-in with several declarations has an
intersection type (one *overload* per declaration, tried in order by the mode
check).  They are written below in QuLog's own declaration syntax and parsed
with the program grammar, so that the checker treats a built-in call exactly
like a call of a declared relation:

    rel append(!list(T), !list(T), ?list(T)), append(?list(T), ?list(T), !list(T))

reads "append may be called with its first two arguments ground, and then
binds the third; or with the third ground, and then binds the first two".

*System hooks* are actions and relations whose type the system declares and
the program defines (``handle_message``, ``poll_sensors``, ...): a program
may give rules for them without a declaration.

The set is the part of QuLog 1.0 that the example corpus uses, plus the
arithmetic functions of the reference manual (section 7.4) and the common list
relations.  Conditions with their own syntax (``type(T, Type)``, ``listof``,
``=?``) are listed in :data:`SPECIAL_FORMS`.

>>> builtin_relation("append", 3).signatures[0].params[2].mode
'?'
>>> builtin_action("remember_for", 2) is not None
True
>>> builtin_relation("no_such_relation", 1) is None
True
"""

from __future__ import annotations

import functools
from typing import Optional

from ..lang import ast as A
from ..lang.classcode import dataclass
from ..syntax.astcache import cached as cached_tree

#: Built-in type names and the number of type arguments each takes
#: (the manual's section 5.2, plus the TeleoR types of percept and action terms).
BUILTIN_TYPES: dict[str, int] = {
    "term": 0,
    "atomic": 0,
    "atom": 0,
    "string": 0,
    "num": 0,
    "int": 0,
    "nat": 0,
    "list": 1,
    "set": 1,
    "agent_handle": 0,  # an agent's name, possibly name@host
    "tel_percept_term": 0,  # any percept fact of the program
    "percept_term": 0,
    "dyn_term": 0,  # a fact of a dyn relation
    "typeE": 1,  # the type of a type
    "atom_naming": 1,
    "term_naming": 1,
}

#: Numeric built-in types, widest last: nat < int < num.
NUMERIC_TYPES = ("nat", "int", "num")

#: Atoms with a meaning to built-ins (``nl_`` is a newline in write_list).
SPECIAL_ATOMS = ("nl_",)

#: Conditions with their own syntax; their variables are bound by them.
SPECIAL_FORMS = {
    "type": "type(T, Type): T is a term of type Type (T must be bound)",
    "listof": "listof(X, L :: C): L is the list of the X for which C holds",
    "=?": "L =? Pattern1 <>? Pattern2 ...: split a ground list or string by patterns",
}

_RELATIONS = """
rel append(!list(T), !list(T), ?list(T)), append(?list(T), ?list(T), !list(T))
    "List3 is List1 followed by List2"
rel member(?T, !list(T)) "member(X, L) is X in L"
rel reverse(!list(T), ?list(T))
rel length(!list(T), ?nat) "the relation form of #"
rel isa(?term, !term) "isa(X, Type) generates the values X of an enumerated type"
rel type(!term, !term) "type(X, Type) tests that X is of type Type"
rel task(?atom, ?term) "task(Name, Call): Call is the procedure call of the running task Name"
rel resources(?atom, ?list(term)) "the resources a running task holds"
rel get_active_resources(?list(term)), get_waiting_resources(?list(term))
rel this_process_name(?atom) "the name of this agent"
rel listof(??term, ?list(term))
"""

_FUNCTIONS = """
fun abs(num) -> num, sqrt(num) -> num, round(num) -> int, floor(num) -> int
fun ceiling(num) -> int, pi() -> num, e() -> num
fun sin(num) -> num, cos(num) -> num, tan(num) -> num
fun asin(num) -> num, acos(num) -> num, atan(num) -> num, atan2(num, num) -> num
fun random_int(int, int) -> int "a random integer between the bounds"
"""

_ACTIONS = """
act remember(!list(term)) "add dyn facts to the belief store"
act forget(!list(??term)) "remove the dyn facts matching the patterns"
act forget_remember(!list(??term), !list(term))
act remember_for(!list(term), !num) "remember facts for a number of seconds"
act write_list(!list(??term)), log_list(!list(??term))
act start_agent(!agent_handle, !atom) "connect to the robot's percept source"
act start_embedded_agent(!num) "poll the sensors every so many seconds"
act start_task(!term, ?atom), start_task(!term, ?atom, !term), start_task(!atom, !term)
    "start a task running a TeleoR procedure call"
act start_named_task(!term, !atom)
act kill_task(!atom)
act subscribe(!string, ?term) "subscribe to pedro notifications matching a pattern"
act thread_sleep(!num)
act wait(??term) "wait until a condition holds"
"""

# Declared by the system, defined (optionally) by the program.
_HOOKS = """
act handle_message(!term, !agent_handle) "called for each message of type message"
act handle_invalid_message(!string, !agent_handle) "called for a message that is not of type message"
act post_process_percepts(!list(tel_percept_term), !list(tel_percept_term))
act init_message_handler(), init_percept_handler(), resources_hook()
act poll_sensors(?list(tel_percept_term)) "embedded agents: read the sensors"
act control_device(!list(term), !list(term)) "embedded agents: send the actions to the motors"
rel overlapping_resources(!list(term), !list(term)) "when two tasks' resources conflict"
"""


@dataclass(frozen=True)
class Builtin:
    """A built-in relation, function or action with its overloads (one per
    declaration, in order)."""

    name: str
    kind: str  # "relation" | "function" | "action"
    signatures: tuple[A.Signature, ...]
    doc: str = ""
    hook: bool = False

    @property
    def arities(self) -> tuple[int, ...]:
        out: list[int] = []
        for s in self.signatures:
            if s.arity not in out:
                out.append(s.arity)
        return tuple(out)

    def overloads(self, arity: int) -> tuple[A.Signature, ...]:
        return tuple(s for s in self.signatures if s.arity == arity)


def _parse(text: str, hook: bool = False) -> dict[str, Builtin]:
    def build() -> A.Module:
        from ..syntax.parser import parse_program  # the parser, only when the cache misses

        return parse_program(text, "<builtins>")

    # parsed once, then read back from the cache (syntax/astcache.py)
    module = cached_tree(text, "<builtins>", "program", A.Module, build)
    table: dict[str, Builtin] = {}
    for item in module.items:
        if not isinstance(item, A.Declaration):
            raise ValueError(f"unexpected item in the built-in declarations: {item!r}")
        kind = {"rel": "relation", "fun": "function", "act": "action"}[item.kind]
        for sig in item.signatures:
            old = table.get(sig.name)
            sigs = (old.signatures if old else ()) + (sig,)
            doc = (old.doc if old else "") or (item.doc or "")
            table[sig.name] = Builtin(sig.name, kind, sigs, doc, hook)
    return table


@functools.lru_cache(maxsize=None)
def _tables() -> dict[str, dict[str, Builtin]]:
    hooks = _parse(_HOOKS, hook=True)
    return {
        "relation": _parse(_RELATIONS),
        "function": _parse(_FUNCTIONS),
        "action": _parse(_ACTIONS),
        "hook": hooks,
    }


def _lookup(kind: str, name: str, arity: Optional[int]) -> Optional[Builtin]:
    b = _tables()[kind].get(name)
    if b is None or (arity is not None and arity not in b.arities):
        return None
    return b


def builtin_relation(name: str, arity: Optional[int] = None) -> Optional[Builtin]:
    """The built-in relation ``name`` (with that arity, when given), or None."""
    return _lookup("relation", name, arity)


def builtin_function(name: str, arity: Optional[int] = None) -> Optional[Builtin]:
    return _lookup("function", name, arity)


def builtin_action(name: str, arity: Optional[int] = None) -> Optional[Builtin]:
    """A built-in QuLog action (``remember``, ``start_task``, ...), or None."""
    return _lookup("action", name, arity)


def system_hook(name: str) -> Optional[Builtin]:
    """A system-declared action or relation that the program may define."""
    return _tables()["hook"].get(name)


def builtin_named(name: str) -> Optional[Builtin]:
    """Any built-in called ``name``, whatever its kind and arity."""
    for kind in ("relation", "function", "action", "hook"):
        b = _tables()[kind].get(name)
        if b is not None:
            return b
    return None


def all_builtins() -> list[Builtin]:
    out: list[Builtin] = []
    for table in _tables().values():
        out.extend(table.values())
    return out
