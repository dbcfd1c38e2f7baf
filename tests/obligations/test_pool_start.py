"""How the obligations pool starts its workers (tr_proofs/obligations/run.py):
forked with the parent's theory and encoding in a process of one thread,
spawned afresh where another thread could hold a lock the fork would copy;
either way the JSON is the one ``--jobs 1`` gives (tests/cli/test_obligations.py)."""

from __future__ import annotations

import threading

import pytest

from conftest import REPO
from tr_proofs.logic.theory import load_theory
from tr_proofs.obligations import run as R
from tr_proofs.obligations.discharge import Workspace
from tr_proofs.obligations.generate import obligations


def _context():
    theory = load_theory(str(REPO / "theories" / "bottle_robot.tr"))
    obs = obligations(theory, theory.task)
    ws = Workspace(theory, theory.task)
    try:
        ctx, init, _ = R._pool_context(theory, theory.task, obs, ws, 20, ws.settings, False)
        return ctx.get_start_method(), init, dict(R._FORK), ws
    finally:
        R._FORK.clear()


def test_a_single_threaded_process_forks_its_workers_with_the_encoding_built():
    if any(t.name != R.SIGNAL_WATCHER for t in threading.enumerate() if t is not threading.current_thread()):
        pytest.skip("an earlier test left a thread running in this process")
    method, init, shared, ws = _context()
    assert (method, init) == ("fork", R._init_forked)
    assert shared["shared"][3] is ws and ws.kernel._encoding is not None


def _with_thread(name):
    stop = threading.Event()
    t = threading.Thread(target=stop.wait, name=name, daemon=True)
    t.start()
    try:
        return _context()
    finally:
        stop.set()
        t.join()


def test_with_another_thread_running_the_workers_are_spawned():
    method, init, shared, _ = _with_thread("some-server-thread")
    assert (method, init) == ("spawn", R._init_worker)
    assert not shared


def test_tr_proves_signal_watcher_does_not_keep_the_workers_from_forking():
    if any(t.name != R.SIGNAL_WATCHER for t in threading.enumerate() if t is not threading.current_thread()):
        pytest.skip("an earlier test left a thread running in this process")
    method, init, _, _ = _with_thread(R.SIGNAL_WATCHER)
    assert (method, init) == ("fork", R._init_forked)
