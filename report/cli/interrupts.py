"""Ctrl-C (SIGINT) and SIGTERM for every command: one line naming the command that resumes the
work, exit code 130, never a traceback, however many signals arrive and whenever they arrive.

:class:`Interrupts` (entered by ``report.cli.inputs.guarded`` around each command):

- the first signal raises KeyboardInterrupt in the main thread (unless it landed where Python
  would swallow the exception with an "Exception ignored" traceback, a finalizer or a hook of
  os.fork: then it is delivered again 50 ms later), so the command unwinds as it
  would on Ctrl-C (a run keeps the checkpoint of its last finished step, the report its finished
  scenes in the cache), and terminates the worker processes the command forked
  (``concurrent.futures`` pools): they ignore SIGINT (the parent owns the interrupt, so no worker
  prints a traceback of its own), and a pool whose workers are gone lets its ``with`` block
  exit at once instead of waiting for every submitted task;
- a second signal while the first is still being handled (a pool shutting down, a file being
  written) stops at once: the line (unless already printed), every worker process terminated,
  ``os._exit(130)``. Results already written are intact: every write is atomic.

The line names the command's resume line: each command sets ``resume`` (a function of the parsed
arguments, :func:`resumes` or :func:`starts_again`) with ``set_defaults``; without one the
command as typed is named.
"""
from __future__ import annotations

import os
import shlex
import signal
import sys
import threading

SIGNALS = (signal.SIGINT, signal.SIGTERM)
EXIT_CODE = 130


class _State:
    """The one active :class:`Interrupts` of this process (forked children read ``active``)."""
    active = None


def _in_forked_child() -> None:
    """After a fork inside a command: the child ignores SIGINT (the parent owns it and stops its
    workers) and dies of SIGTERM at once (its parent's handler is not its own)."""
    if _State.active is not None:
        _State.active = None
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_DFL)


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_in_forked_child)


def _children(forked_only: bool):
    """The live multiprocessing children of this process (none when multiprocessing was never
    imported); ``forked_only``: those started by fork, which ignore SIGINT (see above)."""
    mp = sys.modules.get("multiprocessing")
    if mp is None:
        return []
    kids = mp.active_children()
    if forked_only:
        kids = [p for p in kids if getattr(getattr(p, "_popen", None), "method", "fork") == "fork"]
    return kids


def _terminate(forked_only: bool) -> None:
    for p in _children(forked_only):
        try:
            p.terminate()
        except (OSError, ValueError, AttributeError):  # gone already, or closed
            pass


#: functions in which Python swallows an exception, printing "Exception ignored in ..." with a
#: traceback: finalizers, and the hooks os.fork runs (logging's locks; multiprocessing forks
#: from popen_fork's _launch, whose only Python callees at the fork are those hooks)
SWALLOWING = frozenset({"__del__", "_acquireLock", "_releaseLock", "_after_at_fork_child_reinit_locks"})
#: seconds after which a signal that landed in one of them is delivered again
DEFER_S = 0.05


def swallowing(frame) -> bool:
    """Whether ``frame`` (where a signal landed) runs inside a function that would swallow the
    KeyboardInterrupt raised there (:data:`SWALLOWING`, or anything os.fork calls back)."""
    f = frame
    while f is not None:
        code = f.f_code
        if code.co_name in SWALLOWING:
            return True
        if f is not frame and code.co_name == "_launch" and code.co_filename.endswith("popen_fork.py"):
            return True
        f = f.f_back
    return False


def _resend(signum) -> None:
    try:
        os.kill(os.getpid(), signum)
    except OSError:
        pass


def command_line(args, drop_force: bool = False) -> str:
    """The command as typed (``args.argv``, set by ``report.cli.main``), shell-quoted; with
    ``drop_force`` without ``--force`` (or an abbreviation of it)."""
    words = list(getattr(args, "argv", None) or [getattr(args, "command", "")])
    if drop_force:
        words = [w for w in words if not (len(w) >= 3 and "--force".startswith(w))]
    return shlex.join(["vacfrac", *words])


def resumes(what: str):
    """A resume line: the command as typed without ``--force`` resumes ``what``."""
    return lambda args: f"`{command_line(args, drop_force=True)}` resumes {what}"


def starts_again(what: str = "nothing was written"):
    """A resume line for a command that keeps nothing of an interrupted run."""
    return lambda args: f"{what}; `{command_line(args)}` starts again"


def interrupted_line(args) -> str:
    """The one line printed on an interrupt (without the ``error: `` prefix)."""
    resume = getattr(args, "resume", None)
    return "interrupted; " + (resume(args) if resume else f"run `{command_line(args)}` again")


class Interrupts:
    """Context manager: SIGINT and SIGTERM as the module docstring says, in the main thread only
    (elsewhere, and with VACFRAC_DEBUG=1, Python's own handling is left alone). ``said(code)``
    marks the command's output complete (its line printed, or its own if it handled the signal,
    as vacfrac sweep does for SIGINT). A KeyboardInterrupt raised without a signal (tests) just
    unwinds."""

    def __init__(self, args):
        self.args = args
        self.signals = 0
        self.printed = False
        self.code = EXIT_CODE
        self._old = None

    def __enter__(self) -> "Interrupts":
        if threading.current_thread() is threading.main_thread():
            self._old = {s: signal.getsignal(s) for s in SIGNALS}
            for s in SIGNALS:
                signal.signal(s, self._handle)
            _State.active = self
        return self

    def said(self, code: int = EXIT_CODE) -> None:
        """The command ended with ``code`` and said what happened (its line, if interrupted)."""
        self.printed, self.code = True, code

    def _handle(self, signum, frame):
        if self.signals == 0 and swallowing(frame):  # raised there, it would be lost: soon again
            threading.Timer(DEFER_S, _resend, (signum,)).start()
            return
        self.signals += 1
        if self.signals == 1:
            _terminate(forked_only=True)
            raise KeyboardInterrupt
        self.stop_now()

    def stop_now(self):
        """Terminate every worker process, say the line once (on a line of its own: a progress
        bar may have been cut mid-line), exit without unwinding any further: with 130, or the
        code the command returned when it handled the signal itself."""
        _terminate(forked_only=False)
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except (OSError, ValueError, RuntimeError):  # closed, a broken pipe, a reentrant write
                pass
        if not self.printed:
            self.printed = True
            try:
                os.write(2, f"\nerror: {interrupted_line(self.args)}\n".encode("utf-8", "replace"))
            except OSError:
                pass
        os._exit(self.code)

    def __exit__(self, *exc):
        if self._old is None:
            return False
        _State.active = None
        if self.signals:  # a real signal: end here, before the interpreter's own shutdown (it
            self.stop_now()  # joins pools and then restores the default handlers)
        for s, h in self._old.items():
            signal.signal(s, h)
        return False
