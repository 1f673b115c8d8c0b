"""One executor for validation's independent tasks (a scene's analysis, a scan's point): in this
process, in a pool of forked processes, or on the workers of a ``distributed.Client``.

One error policy everywhere: a task that raises an exception yields an
:class:`~validation.failure.AnalysisError` (its type and message, one line) as its result
and the other tasks go on; the caller decides what a failure means (the report shows it, a scan
refuses to write its table). KeyboardInterrupt and SystemExit are not caught. On a client, a task
that raises is retried ``retries`` times first (a worker that dies is retried by the scheduler
itself, up to its ``allowed-failures``).

Progress: ``progress(event, label)`` hears ``"started"`` as a task is handed out, ``"step"`` after
each push of a running sweep (in this process or a pool: the task function is given an
``on_step`` callable, None on a client), ``"phase"`` when the task calls ``on_step("...")``
with the name of a new stage of its work (a scene's bisections after its sweep), ``"done"`` as it
finishes and ``"tick"`` (label None)
at least once a second while a pool is busy; ``on_result(label, result)`` gets each result as it
arrives (before its "done").
"""
from __future__ import annotations

import concurrent.futures as cf
import contextlib
import multiprocessing
import os
import queue
import time

from sim.version import code_version

from .failure import AnalysisError

#: Tasks a client retries after an exception in them
RETRIES = 2
#: seconds an interrupted pool's workers get to end on SIGTERM before SIGKILL
WORKER_GRACE_S = 1.0


def _guarded(fn, args, on_step):
    try:
        return fn(*args, on_step=on_step)
    except Exception as exc:  # noqa: BLE001 -- the error policy: a failed task is a result
        return AnalysisError.of(exc)


def run_tasks(fn, tasks: dict, *, jobs=None, client=None, progress=None, on_result=None,
              retries: int = RETRIES, task_key=None) -> dict:
    """``{label: fn(*tasks[label], on_step=...)}`` of every task (label -> tuple of arguments), in
    the order given (the costliest first is the caller's to choose): on ``client`` when given,
    else in ``jobs`` processes (default os.cpu_count(); 1, or a single task: in this process).
    ``task_key(label)``: the key of a task on the client (default: dask's own). See the module
    docstring for the error policy and the callbacks."""
    jobs = jobs or os.cpu_count() or 1
    if jobs < 1:
        raise ValueError(f"jobs must be an integer >= 1, got {jobs}")
    code_version()  # fixed once per process: forked workers inherit it, so one run = one version
    say = progress or (lambda event, label: None)
    out = {}

    def finish(label, result):
        out[label] = result
        if on_result is not None:
            on_result(label, result)
        say("done", label)
    if client is not None:
        _on_client(client, fn, tasks, say, finish, retries, task_key)
    elif jobs == 1 or len(tasks) <= 1:
        for label, args in tasks.items():
            say("started", label)
            finish(label, _guarded(fn, args, lambda stage=None, label=label: say(_event(stage), label)))
    else:
        _in_pool(fn, tasks, min(jobs, len(tasks)), say, finish)
    return {label: out[label] for label in tasks}


def _on_client(client, fn, tasks, say, finish, retries, task_key):
    from distributed import as_completed  # the optional cluster: imported only when one is used
    futs = {}
    for i, (label, args) in enumerate(tasks.items()):
        say("started", label)
        kw = {} if task_key is None else {"key": task_key(label)}
        futs[client.submit(fn, *args, on_step=None, retries=retries, priority=-i, pure=False,
                           **kw)] = label
    # the results are gathered by the client's event loop, not by fut.result() here: this thread
    # only waits in as_completed (plain Python), where a Ctrl-C is safe to raise (one inside
    # distributed.utils.sync, just begun, makes dask log a NameError traceback)
    for fut, got in as_completed(list(futs), with_results=True, raise_errors=False):
        if fut.status == "error" or isinstance(got, BaseException):  # (type, exc, tb) or a
            got = AnalysisError.of(got if isinstance(got, BaseException) else got[1])  # CancelledError
        finish(futs[fut], got)


def _event(stage) -> str:
    """The event of an ``on_step(stage)`` call: a push ("step"), or a new stage ("phase")."""
    return "step" if stage is None else "phase"


_EVENTS = None      # a pool worker's queue of progress events, set by _worker_init


def _worker_init(events):
    global _EVENTS
    _EVENTS = events


def _in_worker(fn, label, args):
    """A task in a pool process, telling the parent when it starts and after every push."""
    _EVENTS.put(("started", label))
    return _guarded(fn, args, lambda stage=None: _EVENTS.put((_event(stage), label)))


def _context():
    """Fork where the platform has it (the workers inherit the code version and the imports)."""
    return multiprocessing.get_context("fork" if "fork" in multiprocessing.get_all_start_methods()
                                       else None)


@contextlib.contextmanager
def forked_pool(workers: int, **kw):
    """A ``ProcessPoolExecutor`` of ``workers`` forked processes (spawned where fork is missing)
    that, left by an exception (a Ctrl-C's KeyboardInterrupt above all), cancels every pending
    future and terminates its workers at once instead of waiting for the running tasks, as a
    plain ``with ProcessPoolExecutor`` block does. What finished is kept by the tasks themselves
    (each writes its cache entry atomically)."""
    pool = cf.ProcessPoolExecutor(max_workers=workers, mp_context=_context(), **kw)
    try:
        yield pool
    except BaseException:
        procs = list((getattr(pool, "_processes", None) or {}).values())
        pool.shutdown(wait=False, cancel_futures=True)
        _end_workers(procs)
        raise
    pool.shutdown(wait=True)


def _end_workers(procs, grace: float = WORKER_GRACE_S) -> None:
    """SIGTERM to every worker, then SIGKILL to those alive after ``grace`` seconds in all: a
    forked worker inherits its parent's signal handlers, and where the command line turns SIGTERM
    into an exception, the pool's worker loop catches it and waits for its next task."""
    for proc in procs:
        with contextlib.suppress(OSError, ValueError, AttributeError):  # gone already
            proc.terminate()
    deadline = time.monotonic() + grace
    for proc in procs:
        with contextlib.suppress(OSError, ValueError, AttributeError):
            proc.join(max(0.0, deadline - time.monotonic()))
            if proc.is_alive():
                proc.kill()
                proc.join(1.0)


def _in_pool(fn, tasks, workers, say, finish):
    events = _context().Queue()
    with forked_pool(workers, initializer=_worker_init, initargs=(events,)) as pool:
        futs = {pool.submit(_in_worker, fn, label, args): label for label, args in tasks.items()}
        pending = set(futs)
        while pending:
            done, pending = cf.wait(pending, timeout=0.5, return_when=cf.FIRST_COMPLETED)
            _drain(events, say)
            for fu in done:
                finish(futs[fu], fu.result())
            say("tick", None)
    _drain(events, say)


def _drain(events, say):
    while True:
        try:
            event, label = events.get_nowait()
        except queue.Empty:
            return
        say(event, label)
