"""The QuLog built-ins (tr_proofs.program.builtins)."""

from __future__ import annotations


import pytest

from tr_proofs.lang import ast as A
from tr_proofs.program.builtins import (
    BUILTIN_TYPES,
    all_builtins,
    builtin_action,
    builtin_function,
    builtin_named,
    builtin_relation,
    system_hook,
)

# What the example corpus calls without declaring (found by reading it).
CORPUS_RELATIONS = [("append", 3), ("reverse", 2), ("isa", 2), ("type", 2), ("task", 2),
                    ("this_process_name", 1), ("resources", 2), ("get_active_resources", 1),
                    ("get_waiting_resources", 1)]
CORPUS_ACTIONS = [("forget", 1), ("forget_remember", 2), ("kill_task", 1), ("log_list", 1),
                  ("remember", 1), ("remember_for", 2), ("start_agent", 2), ("start_embedded_agent", 1),
                  ("start_named_task", 2), ("start_task", 2), ("start_task", 3), ("subscribe", 2),
                  ("thread_sleep", 1), ("wait", 1), ("write_list", 1)]
CORPUS_HOOKS = ["handle_message", "handle_invalid_message", "post_process_percepts", "init_message_handler",
                "init_percept_handler", "poll_sensors", "control_device", "resources_hook", "overlapping_resources"]


@pytest.mark.parametrize("name, arity", CORPUS_RELATIONS)
def test_corpus_relations_are_built_in(name, arity):
    assert builtin_relation(name, arity) is not None


@pytest.mark.parametrize("name, arity", CORPUS_ACTIONS)
def test_corpus_actions_are_built_in(name, arity):
    assert builtin_action(name, arity) is not None


@pytest.mark.parametrize("name", CORPUS_HOOKS)
def test_system_hooks(name):
    hook = system_hook(name)
    assert hook is not None and hook.hook


def test_wrong_arity_is_not_a_builtin():
    assert builtin_relation("append", 2) is None
    assert builtin_action("remember", 2) is None
    assert builtin_relation("frobnicate") is None


def test_append_has_two_modes():
    modes = [[p.mode for p in s.params] for s in builtin_relation("append").overloads(3)]
    assert modes == [["!", "!", "?"], ["?", "?", "!"]]


def test_member_binds_its_element_from_a_ground_list():
    sig = builtin_relation("member", 2).signatures[0]
    assert [p.mode for p in sig.params] == ["?", "!"]
    assert sig.params[1].base_type == A.TypeName("list", (A.TypeVar("T"),))


def test_arithmetic_functions_have_result_types():
    assert builtin_function("sqrt", 1).signatures[0].result == A.TypeName("num")
    assert builtin_function("round", 1).signatures[0].result == A.TypeName("int")
    assert builtin_function("random_int", 2) is not None


def test_every_builtin_mentions_only_known_types():
    def names(t):
        if isinstance(t, A.ModedType):
            yield from names(t.type) if t.type is not None else ()
        elif isinstance(t, A.TypeName):
            yield t.name
            for a in t.args:
                yield from names(a)

    for b in all_builtins():
        for sig in b.signatures:
            for p in sig.params:
                for n in names(p.type):
                    assert n in BUILTIN_TYPES, (b.name, n)


def test_builtin_named_finds_any_kind():
    assert builtin_named("start_task").kind == "action"
    assert builtin_named("sqrt").kind == "function"
    assert builtin_named("overlapping_resources").kind == "relation"
