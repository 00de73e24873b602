"""Subprocess checks started at the beginning of the run, on the machine's second core.

Most of the suite runs in the pytest process on one core (the solves hold BLAS to one thread).
The tests that only run a command and judge its exit status and output (the example scripts,
mypy, the MkDocs build) do not need that process: ``tests/conftest.py`` queues the commands of
the collected ones when collection ends, and one worker thread runs them one after the other,
each in its own subprocess, while the in-process tests run. A test then asks for its result
with [result][]: the same command, the same arguments, environment and timeout as when the test
ran it itself, so the test and its assertions are unchanged; only *when* the command ran moves.

- A test whose command the worker has not started takes it off the queue and runs it itself,
  so no test waits behind another one's command.
- A command that the test asks for and that was never queued (a test run alone with ``-p
  no:...`` or a changed command) simply runs in the test.
- Nothing is cached between runs: every run of the suite runs every command once.
- Under ``pytest -n`` (pytest-xdist, the README's command) the workers already share the
  cores: nothing is queued, and each test runs its command itself.
"""

from __future__ import annotations

import subprocess
import threading
from collections.abc import Callable, Hashable
from dataclasses import dataclass, field
from typing import Any

__all__ = ["queue_command", "result", "run_command", "start", "stop"]


@dataclass
class _Job:
    run: Callable[[], Any]
    state: str = "queued"  # queued -> running -> done (or taken: the test runs it itself)
    value: Any = None
    error: BaseException | None = None
    done: threading.Event = field(default_factory=threading.Event)


_jobs: dict[Hashable, _Job] = {}
_order: list[Hashable] = []
_lock = threading.Lock()
_stopping = threading.Event()
_worker: threading.Thread | None = None
_running: set[subprocess.Popen] = set()  # the worker's subprocess, killed if the session ends


def queue_command(key: Hashable, run: Callable[[], Any]) -> None:
    """Queue ``run`` (a function that runs one command and returns what the test judges) under
    ``key``; the first queued runs first."""
    with _lock:
        if key not in _jobs:
            _jobs[key] = _Job(run)
            _order.append(key)


def _next() -> _Job | None:
    with _lock:
        for key in _order:
            job = _jobs[key]
            if job.state == "queued":
                job.state = "running"
                return job
    return None


def _execute(job: _Job) -> None:
    try:
        job.value = job.run()
    except BaseException as exc:  # handed to the test that asks for it
        job.error = exc
    finally:
        job.state = "done"
        job.done.set()


def _work() -> None:
    while not _stopping.is_set() and (job := _next()) is not None:
        _execute(job)


def start() -> None:
    """Start the worker thread (once), if anything is queued."""
    global _worker
    if _worker is None and _order:
        _worker = threading.Thread(target=_work, name="background-commands", daemon=True)
        _worker.start()


def stop() -> None:
    """End of the session: start no other command and kill the one the worker runs (a test
    that needed it has already had it; what is left was deselected or skipped by ``-x``)."""
    _stopping.set()
    if _worker is not None and _worker.is_alive():
        for proc in list(_running):
            proc.kill()
        _worker.join(timeout=60)


def result(key: Hashable, run: Callable[[], Any]) -> Any:
    """What ``run()`` returns (or raises): from the worker when it ran or runs the command queued
    under ``key``, else by running ``run`` here."""
    with _lock:
        job = _jobs.get(key)
        if job is None or job.state == "queued":
            job = _Job(run, state="taken")
            _jobs[key] = job
            mine = True
        else:
            mine = False
    if mine:
        _execute(job)
    else:
        job.done.wait()
    if job.error is not None:
        raise job.error
    return job.value


def run_command(args: list[str], *, timeout: float, **kwargs: Any) -> subprocess.CompletedProcess:
    """``subprocess.run(args, capture_output=True, text=True, timeout=timeout, **kwargs)``,
    killable by [stop][] while it runs."""
    with subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                          **kwargs) as proc:
        _running.add(proc)
        try:
            out, err = proc.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.communicate()
            raise
        finally:
            _running.discard(proc)
    return subprocess.CompletedProcess(args, proc.returncode, out, err)
