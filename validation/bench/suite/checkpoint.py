"""The checkpoint benchmark: what a save costs as a sweep grows (``vacfrac bench checkpoint``).

A sweep of m = 4 (n = 3, one vacancy) over 0 to 10 % in 2500 and in 10000 pushes (the issue's
sizes) runs once without a checkpoint (the compute) and once as ``vacfrac run`` runs it, in a run
folder with its checkpoint; every ``save`` of the second run is timed on its own (wall clock,
``time.perf_counter``) and the bytes it hands to the kernel are counted (``wchar`` of
``/proc/self/io``: every ``write`` of the process, whatever file it goes to; None where there is
no /proc). A save that costs the step's data takes the same time and writes the same bytes at the
first pushes as at the last, whatever the number of pushes; one that rewrites the whole sweep
grows linearly with the step, and the sweep quadratically.

Definitions (seconds, bytes)

compute_s        the sweep without a checkpoint
checkpointed_s   the same sweep with its checkpoint (compute plus every save), not instrumented
save_s_mean      the mean time of a save over the sweep
save_s_first, save_s_last
                 the median time of a save over the first and the last tenth of the pushes
bytes_first, bytes_last
                 the median bytes written by a save over the first and the last tenth
folder_bytes     the run folder's size at the end (every file, the lock included)
"""
from __future__ import annotations

import statistics
import tempfile
import time
from pathlib import Path

from sim.protocol import run
from sim.scene import named_scene
from sim.store.run_folder import RunFolder

from ..machine import header
from ..records import CheckpointResult

PUSHES = (2500, 10000)
M = 4
STRAIN_MAX = 0.10


def written_bytes() -> int | None:
    """Bytes this process has passed to ``write`` so far (``wchar`` of /proc/self/io), or None."""
    try:
        with open("/proc/self/io", "rb") as fh:
            for line in fh:
                if line.startswith(b"wchar:"):
                    return int(line.split()[1])
    except OSError:
        pass
    return None


class TimedCheckpoint:
    """A checkpoint (``load``/``save``, sim.store.checkpoint) whose every save is timed and whose bytes
    written are counted; ``seconds[k]``, ``nbytes[k]``: of the save after push k + 1."""

    def __init__(self, checkpoint):
        self.checkpoint, self.seconds, self.nbytes = checkpoint, [], []

    def load(self):
        return self.checkpoint.load()

    def save(self, state) -> None:
        b0 = written_bytes()
        t0 = time.perf_counter()
        self.checkpoint.save(state)
        self.seconds.append(time.perf_counter() - t0)
        b1 = written_bytes()
        self.nbytes.append(None if b0 is None or b1 is None else b1 - b0)


def _median(values):
    values = [v for v in values if v is not None]
    return statistics.median(values) if values else None


def bench_scene(pushes: int, m: int = M, strain_max: float = STRAIN_MAX):
    """The scene of the benchmark: one vacancy at m = ``m``, 0 to ``strain_max`` in ``pushes``."""
    return named_scene("one-point", m=m, strain_step=strain_max / pushes, strain_max=strain_max,
                       stop="strain_max")


def _checkpointed(scene, folder, timed: bool):
    """(wall time, final state, the checkpoint, bytes of the run folder) of ``scene``'s sweep as
    ``vacfrac run`` makes it, in a fresh run folder under ``folder``; with ``timed`` the checkpoint
    is a TimedCheckpoint (reading /proc around each save costs ~0.1 ms: the wall time reported is
    that of a sweep without it)."""
    with tempfile.TemporaryDirectory(dir=folder, prefix="vacfrac-bench-checkpoint-") as tmp:
        out = Path(tmp) / "run"
        with RunFolder(out, scene) as rf:
            ck = TimedCheckpoint(rf.checkpoint()) if timed else rf.checkpoint()
            t0 = time.perf_counter()
            state = run(scene, checkpoint=ck)
            wall = time.perf_counter() - t0
        folder_bytes = sum(p.stat().st_size for p in out.rglob("*") if p.is_file())
    return wall, state, ck, folder_bytes


def time_saves(pushes: int, m: int = M, strain_max: float = STRAIN_MAX, folder=None,
               progress=None) -> dict:
    """One row of the benchmark (see the module docstring) for ``pushes`` pushes; the run folder is
    a fresh temporary folder under ``folder`` (default: the system's), removed afterwards."""
    say = progress or (lambda msg: None)
    scene = bench_scene(pushes, m, strain_max)
    run(bench_scene(10, m, strain_max))  # the kernels loaded or compiled, untimed
    t0 = time.perf_counter()
    plain = run(scene)
    compute_s = time.perf_counter() - t0
    say(f"m = {m}, {pushes} pushes: compute {compute_s:.2f} s")
    checkpointed_s = _checkpointed(scene, folder, timed=False)[0]
    _, state, timed, folder_bytes = _checkpointed(scene, folder, timed=True)
    if [s.energy for s in state.steps] != [s.energy for s in plain.steps]:
        raise RuntimeError("the checkpointed sweep differs from the plain one")
    tenth = max(len(timed.seconds) // 10, 1)
    row = dict(m=m, n_particles=scene.n_particles, pushes=pushes, saves=len(timed.seconds),
               compute_s=compute_s, checkpointed_s=checkpointed_s,
               save_s_total=sum(timed.seconds), save_s_mean=statistics.fmean(timed.seconds),
               save_s_first=_median(timed.seconds[:tenth]),
               save_s_last=_median(timed.seconds[-tenth:]),
               bytes_first=_median(timed.nbytes[:tenth]), bytes_last=_median(timed.nbytes[-tenth:]),
               folder_bytes=folder_bytes)
    say(f"m = {m}, {pushes} pushes: checkpointed {checkpointed_s:.2f} s, a save "
        f"{row['save_s_first'] * 1e3:.2f} ms at the first tenth, {row['save_s_last'] * 1e3:.2f} ms "
        f"at the last")
    return row


def checkpoint_benchmark(pushes=PUSHES, m: int = M, strain_max: float = STRAIN_MAX, folder=None,
                         progress=None) -> CheckpointResult:
    """:func:`time_saves` at each number of ``pushes``, with the machine's header."""
    rows = [time_saves(int(p), m, strain_max, folder, progress) for p in pushes]
    return CheckpointResult(**header(), benchmark="checkpoint", rows=rows)
