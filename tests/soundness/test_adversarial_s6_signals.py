"""Adversarial review, session 6: a signal that arrives while ctypes converts
the arguments of a foreign call (every Z3 call of the encoder goes through
ctypes) must end the run as any other interrupt does: "interrupted by
SIGINT", exit 130, never "internal error ... this is a bug in tr-proofs".

Seen on main d7fbdcf with `tr-prove obligations --jobs 1
theories/tower_builder.tr` interrupted about 5 s in (one run in six):

    error: internal error: ArgumentError: argument 2: Interrupted: SIGINT (at z3core.py:3362)

ctypes wraps an exception raised while it converts an argument (here the
signal handler's ``Interrupted``, raised between two bytecodes of a
conversion written in Python) in ``ctypes.ArgumentError``."""

from __future__ import annotations

import ctypes
import os
import signal

import pytest

from tests.conftest import THEORIES


class _ArgumentThatIsInterrupted:
    """A foreign call's argument type whose conversion receives SIGINT (the
    signal is real, and so is the handler the command runs under)."""

    @classmethod
    def from_param(cls, value):
        os.kill(os.getpid(), signal.SIGINT)
        for _ in range(10_000):  # the handler runs between these bytecodes
            pass
        return ctypes.c_int(value)


@pytest.mark.xfail(strict=True, reason="main d7fbdcf: an Interrupted wrapped by ctypes in ArgumentError is reported "
                   "as an internal error (exit 1) instead of an interrupt (exit 130)")
def test_an_interrupt_inside_a_foreign_call_is_an_interrupt(cli, monkeypatch):
    from tr_proofs.commands import lint

    libc_abs = ctypes.CDLL(None).abs
    libc_abs.argtypes = [_ArgumentThatIsInterrupted]
    libc_abs.restype = ctypes.c_int

    def run(args, out):
        return libc_abs(-3)

    monkeypatch.setattr(lint, "run", run)
    ran = cli("lint", THEORIES / "bottle_robot.tr")
    assert "internal error" not in ran.stderr, ran.stderr
    assert "interrupted by SIGINT" in ran.stderr
    assert ran.returncode == 128 + signal.SIGINT
