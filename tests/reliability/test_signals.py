"""Issue 17, signals and processes: SIGINT (Ctrl-C) and SIGTERM in the middle
of a Z3 query that would take minutes stop tr-prove within two seconds, with
exit status 130 or 143, one JSON document under --json, and no process left
behind (the pool's workers included); ``explain --step`` takes Ctrl-C and
Ctrl-D; ``--jobs`` above the number of cores is capped.

The hard query is factoring a 24-digit semiprime in nonlinear integer
arithmetic.  Waits are generous but bounded (a loaded two-core machine), and
every process the test starts is killed in a ``finally``."""

from __future__ import annotations

import json
import os
import pty
import signal
import subprocess
import sys
import time

import pytest

from reliability.support import BOTTLE, FACTORING, TURN_PROOF, child_env

SEMIPRIME = "999999999989 * 1000000000039"

HARD_OBLIGATIONS = f"""\
percept pair(int, int)
durative go()
tel t()
t() {{
  pair(A, B) & A > 1 & B > 1 & A * B = {SEMIPRIME} ~> go()
  true ~> ()
}}
task t()
"""


def _stat(pid: int):
    """(state, ppid, session, cpu seconds) of a process, or None once it is gone."""
    try:
        with open(f"/proc/{pid}/stat") as fh:
            text = fh.read()
    except OSError:
        return None
    fields = text[text.rindex(")") + 2:].split()
    ticks = os.sysconf("SC_CLK_TCK")
    return fields[0], int(fields[1]), int(fields[3]), (int(fields[11]) + int(fields[12])) / ticks


def _session(sid: int) -> list[int]:
    """The live (not zombie) processes of a session."""
    out = []
    for name in os.listdir("/proc"):
        if name.isdigit():
            st = _stat(int(name))
            if st is not None and st[2] == sid and st[0] != "Z":
                out.append(int(name))
    return out


def _wait_for(condition, limit: float, what: str):
    deadline = time.monotonic() + limit
    while time.monotonic() < deadline:
        if condition():
            return
        time.sleep(0.1)
    pytest.fail(f"waited {limit} s for {what}")


def _interrupt_in_the_middle(args, signum: int, busy, tmp_path):
    """Start ``tr-prove ARGS`` in its own session, wait until ``busy(pid)``
    says Z3 is at work, send ``signum``; return (status, seconds to exit,
    stdout, stderr, processes left)."""
    proc = subprocess.Popen([sys.executable, "-m", "tr_proofs.cli", *map(str, args)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, env=child_env(), cwd=tmp_path, start_new_session=True)
    try:
        _wait_for(lambda: proc.poll() is not None or busy(proc.pid), 180, "the hard query to start")
        assert proc.poll() is None, proc.communicate()
        sent = time.monotonic()
        proc.send_signal(signum)
        try:
            out, err = proc.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            pytest.fail(f"tr-prove did not stop within 30 s of {signal.Signals(signum).name}")
        took = time.monotonic() - sent
        # the multiprocessing helpers see their pipes close and go; give them a moment
        deadline = time.monotonic() + 5
        while _session(proc.pid) and time.monotonic() < deadline:
            time.sleep(0.1)
        return proc.returncode, took, out.decode(), err.decode(), _session(proc.pid)
    finally:
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        proc.wait(10)


def _cpu_at_least(seconds: float):
    def busy(pid: int) -> bool:
        st = _stat(pid)
        return st is not None and st[3] >= seconds
    return busy


def _workers_busy(seconds: float):
    """Two worker processes, one of them with ``seconds`` of CPU (in Z3 by then)."""
    def busy(pid: int) -> bool:
        # the pool's workers: forked children of tr-prove, or spawned ones
        # (not multiprocessing's resource tracker)
        workers = [p for p in _session(pid) if p != pid and _stat(p) and _stat(p)[1] == pid
                   and b"resource_tracker" not in open(f"/proc/{p}/cmdline", "rb").read()]
        return len(workers) >= 2 and any((_stat(p) or ("", 0, 0, 0))[3] >= seconds for p in workers)
    return busy


@pytest.mark.parametrize("signum, status", [(signal.SIGINT, 130), (signal.SIGTERM, 143)], ids=["SIGINT", "SIGTERM"])
def test_a_signal_stops_verify_in_the_middle_of_a_hard_query(tmp_path, signum, status):
    theory = tmp_path / "factor.tr"
    theory.write_text(FACTORING, encoding="utf-8")
    args = ["verify", theory, "--ltl", f"G(not (a > 1 & b > 1 & a * b = {SEMIPRIME}))", "--timeout", "600",
            "--no-physics", "--json"]
    code, took, out, err, left = _interrupt_in_the_middle(args, signum, _cpu_at_least(3.0), tmp_path)
    assert code == status, (code, err)
    assert took < 2.0, took
    assert left == []
    doc = json.loads(out)  # one JSON document, even for an interrupt
    assert doc["error"] == "interrupted" and doc["signal"] == signal.Signals(signum).name
    assert "internal error" not in err and "Traceback" not in err


@pytest.mark.parametrize("signum, status", [(signal.SIGINT, 130), (signal.SIGTERM, 143)], ids=["SIGINT", "SIGTERM"])
def test_a_signal_stops_obligations_and_its_workers(tmp_path, signum, status):
    if (len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1) < 2:
        pytest.skip("--jobs 2 is capped to one worker on a single core")
    theory = tmp_path / "factor.tr"
    theory.write_text(HARD_OBLIGATIONS, encoding="utf-8")
    args = ["obligations", theory, "--jobs", "2", "--timeout", "600"]
    code, took, out, err, left = _interrupt_in_the_middle(args, signum, _workers_busy(2.0), tmp_path)
    assert code == status, (code, err)
    assert took < 2.0, took
    assert left == [], [open(f"/proc/{p}/cmdline", "rb").read() for p in left if os.path.exists(f"/proc/{p}")]
    assert "interrupted" in err and "Traceback" not in err


@pytest.mark.parametrize("signum, status", [(signal.SIGINT, 130), (signal.SIGTERM, 143)], ids=["SIGINT", "SIGTERM"])
def test_a_signal_in_the_middle_of_simulate_json_still_leaves_one_json_document(tmp_path, signum, status):
    # simulate --json writes its document a step at a time; interrupted
    # midway it printed a second document (the interrupt's) after half of
    # the first: no JSON reader could take it
    batches = ["[]", "[see(bottle, far, left)]", "[see(bottle, close, centre)]"]
    run = tmp_path / "long.percepts"
    run.write_text("".join(batches[k % 3] + "\n" for k in range(2000)), encoding="utf-8")
    proc = subprocess.Popen([sys.executable, "-m", "tr_proofs.cli", "simulate", str(BOTTLE), "--percepts", str(run), "--json"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=child_env(), start_new_session=True)
    try:
        out = b""
        deadline = time.monotonic() + 240
        while out.count(b'"step"') < 20 and time.monotonic() < deadline:  # some steps are out
            chunk = os.read(proc.stdout.fileno(), 65536)
            if not chunk:
                break
            out += chunk
        assert proc.poll() is None, "simulate ended before the signal"
        proc.send_signal(signum)
        rest, err = proc.communicate(timeout=60)
    finally:
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        proc.wait(10)
    assert proc.returncode == status, (proc.returncode, err)
    doc = json.loads((out + rest).decode("utf-8"))  # one document, closed
    assert doc["status"] == "interrupted" and doc["error"] == "interrupted", {k: v for k, v in doc.items() if k != "steps"}
    assert doc["signal"] == signal.Signals(signum).name
    assert 0 < len(doc["steps"]) < 2000
    assert b"Traceback" not in err and b"interrupted by" in err


def _explain_on_a_terminal(keys: bytes, signum=None):
    """``explain --step`` with a pseudo-terminal as stdin and stdout; after the
    first line has been shown, type ``keys`` (or send ``signum``)."""
    master, slave = pty.openpty()
    proc = subprocess.Popen([sys.executable, "-m", "tr_proofs.cli", "explain", TURN_PROOF, "--step"], stdin=slave,
                            stdout=slave, stderr=subprocess.PIPE, env=child_env(), start_new_session=True)
    os.close(slave)
    shown = b""
    try:
        deadline = time.monotonic() + 240
        while b"\n" not in shown and time.monotonic() < deadline:
            import select

            ready, _, _ = select.select([master], [], [], 1)
            if ready:
                shown += os.read(master, 4096)
        assert b"\n" in shown, "explain showed nothing"
        time.sleep(1.0)  # it is waiting for a key by now
        if signum is not None:
            proc.send_signal(signum)
        else:
            os.write(master, keys)
        code = proc.wait(30)
        return code, proc.stderr.read().decode()
    finally:
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        proc.wait(10)
        os.close(master)


def test_explain_step_takes_ctrl_d_as_the_rest_at_once():
    code, err = _explain_on_a_terminal(b"\x04")  # Ctrl-D: end of input
    assert code == 0, err
    assert "Traceback" not in err


def test_explain_step_takes_ctrl_c():
    code, err = _explain_on_a_terminal(b"", signal.SIGINT)
    assert code == 130, err
    assert "Traceback" not in err


def test_jobs_above_the_core_count_is_capped(monkeypatch):
    from tr_proofs.commands import obligations as command
    from tr_proofs.obligations import run as run_module

    seen = {}

    def fake_run(theory, task, **kw):
        seen["jobs"] = kw["jobs"]
        raise KeyboardInterrupt

    monkeypatch.setattr(run_module, "run_obligations", fake_run)
    from tr_proofs.cli import main

    from conftest import REPO

    main(["obligations", str(REPO / "theories" / "bottle_robot.tr"), "--jobs", "64"])
    assert seen["jobs"] == run_module.default_jobs() <= (os.cpu_count() or 1)
    del command
