"""The report's progress on stderr: one bar per phase (scenes, stress, branch study, figures,
writing), each phase named while it runs, so that no stretch of work sits silent behind a bar that
looks finished.

:class:`BuildProgress` opens the phases one after the other; a phase with tasks is a
:class:`PhaseProgress`, the ``progress(event, label)`` of :func:`validation.executor.run_tasks`
("started", "step" after each push, "phase" when a scene's sweep is done and its bisections begin,
"done", "tick"). Its bar counts *expected work*, not tasks: each task weighs its expected cost
(``weights``: the previous build's run time of that scene where known, else an estimate from its
size and pushes), so the time left means something when the largest scenes run first.

On a terminal the bars are tqdm's (redrawn at most every 0.5 s). When stderr is not a terminal,
or is one of no width (a 0-column pty), the display is plain text: one line when a phase starts,
one at most every 30 s while it runs, one when it ends, never a blank line.
"""
from __future__ import annotations

import os
import sys
import time

from tqdm import tqdm

#: seconds between two plain-text lines of a running phase
PLAIN_INTERVAL_S = 30.0
#: seconds between two redraws of a bar on a terminal
TTY_INTERVAL_S = 0.5


def _columns(stream) -> int:
    """The width of ``stream``'s terminal, 0 when it is none (or reports none)."""
    try:
        if not stream.isatty():
            return 0
        return os.get_terminal_size(stream.fileno()).columns
    except (AttributeError, OSError, ValueError):
        return 0


def _clock(s: float) -> str:
    m, s = divmod(int(s), 60)
    return f"{m:d}:{s:02d}"


class PhaseProgress:
    """One phase with tasks: ``progress(event, label)`` (see the module docstring), a bar over the
    tasks' expected work. ``weights``: label -> expected cost (any unit, > 0); a label not in it
    weighs the mean of the others (1 without any). ``pushes``: the tasks report their pushes
    (scenes' sweeps), shown beside each running one."""

    def __init__(self, name: str, n_tasks: int, unit: str, stream, plain: bool, weights=None,
                 clock=time.monotonic, pushes: bool = True):
        self.name, self.unit, self.n_tasks, self.pushes = name, unit, n_tasks, pushes
        self.stream, self.plain, self.clock = stream, plain, clock
        self.weights = {k: float(v) for k, v in (weights or {}).items() if v and v > 0}
        self.mean_weight = (sum(self.weights.values()) / len(self.weights)) if self.weights else 1.0
        self.total = (sum(self.weights.values()) if len(self.weights) == n_tasks and n_tasks
                      else None)
        self.started, self.done, self.work = 0, 0, 0.0
        self.running: dict = {}
        self.bisecting: set = set()
        self.t0 = clock()
        self._last_plain = self.t0
        self.bar = None
        if not plain:
            self.bar = tqdm(total=self.total or max(n_tasks, 1) * self.mean_weight, file=stream,
                            desc=name, dynamic_ncols=True, mininterval=TTY_INTERVAL_S, leave=True,
                            bar_format="{desc}: {percentage:3.0f}% of the expected work {bar} "
                                       "{postfix} [{elapsed} elapsed, {remaining} left]")
        self._show(force=True)

    def weight(self, label) -> float:
        return self.weights.get(label, self.mean_weight)

    def status(self) -> str:
        """The phase's state in words: tasks done, started, and the running ones with their
        pushes (and "bisecting" once a scene's sweep is done)."""
        def what(lab, n):
            said = ([f"{n} pushes"] if self.pushes else []) + (["bisecting"] if lab in self.bisecting
                                                                 else [])
            return f"{lab} ({', '.join(said)})" if said else lab
        running = ", ".join(what(lab, n) for lab, n in self.running.items())
        return (f"{self.done}/{self.n_tasks} {self.unit} done, {self.started} started"
                + (f"; running {running}" if running else ""))

    def fraction(self) -> float:
        """Expected work done, as a fraction of the phase's."""
        total = self.total or max(self.n_tasks, 1) * self.mean_weight
        return min(self.work / total, 1.0) if total else 1.0

    def __call__(self, event: str, label) -> None:
        if event == "started":
            self.started += 1
            self.running[label] = 0
        elif event == "step" and label in self.running:
            self.running[label] += 1
        elif event == "phase" and label in self.running:
            self.bisecting.add(label)
        elif event == "done":
            self.running.pop(label, None)
            self.bisecting.discard(label)
            self.done += 1
            self.work += self.weight(label)
            if self.bar is not None:
                self.bar.update(self.weight(label))
        self._show()

    def _show(self, force: bool = False) -> None:
        if self.bar is not None:
            self.bar.set_postfix_str(self.status(), refresh=False)
            self.bar.update(0)  # redrawn at most every mininterval
            return
        now = self.clock()
        if force or now - self._last_plain >= PLAIN_INTERVAL_S:
            self._last_plain = now
            self.stream.write(f"report: {self.name}: {100 * self.fraction():.0f}% of the expected "
                              f"work, {self.status()} [{_clock(now - self.t0)} elapsed]\n")
            self.stream.flush()

    def close(self, finished: bool = True) -> None:
        """End the display; ``finished`` False: the phase was stopped (an interrupt, an error)."""
        if self.bar is not None:
            self.bar.set_postfix_str(self.status(), refresh=False)
            self.bar.close()
        else:
            how = "done" if finished else "stopped"
            self.stream.write(f"report: {self.name} {how}: {self.done}/{self.n_tasks} {self.unit} "
                              f"{'' if finished else 'done '}in {_clock(self.clock() - self.t0)}\n")
            self.stream.flush()


class BuildProgress:
    """The phases of one build, in order: ``tasks(name, n, unit, weights)`` opens a phase with a
    bar (a :class:`PhaseProgress`, closed when the next phase opens), ``step(name)`` one without
    tasks (named on its own line until the next begins); ``close(finished)`` ends the last one,
    saying "stopped" when the build did not finish it."""

    def __init__(self, phases=(), stream=None, clock=time.monotonic):
        self.stream = stream if stream is not None else sys.stderr
        self.plain = _columns(self.stream) == 0
        self.phases = tuple(phases)
        self.clock = clock
        self.current = None
        self._step = None

    def _label(self, name: str) -> str:
        if name in self.phases:
            return f"[{self.phases.index(name) + 1}/{len(self.phases)}] {name}"
        return name

    def _end(self, finished: bool = True) -> None:
        if self.current is not None:
            self.current.close(finished)
            self.current = None
        if self._step is not None:
            name, t0 = self._step
            self._write(f"report: {name} {'done' if finished else 'stopped'} after "
                        f"{_clock(self.clock() - t0)}")
            self._step = None

    def _write(self, line: str) -> None:
        self.stream.write(line + "\n")
        self.stream.flush()

    def tasks(self, name: str, n: int, unit: str, weights=None, pushes=True) -> PhaseProgress:
        self._end()
        self.current = PhaseProgress(self._label(name), n, unit, self.stream, self.plain, weights,
                                     self.clock, pushes)
        return self.current

    def step(self, name: str, what: str = "") -> None:
        self._end()
        self._step = (self._label(name), self.clock())
        self._write(f"report: {self._label(name)}{': ' + what if what else ''} ...")

    def close(self, finished: bool = True) -> None:
        """End the last phase; ``finished`` False: the build was stopped in it."""
        self._end(finished)
