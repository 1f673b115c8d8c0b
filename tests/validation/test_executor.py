"""validation.executor: one error policy in this process and in a pool (a task that raises is an
AnalysisError result naming the exception, the others finish), the progress events of each task
in order; validation.cache.cached: computed once, read back after, recomputed when forced or
when the entry is damaged."""
import time
from concurrent.futures import wait
from concurrent.futures.process import EXTRA_QUEUED_CALLS

import pytest

from validation.cache import cached
from validation.executor import forked_pool, run_tasks
from validation.failure import AnalysisError, ok
from validation.layering.geometry import Layering


def _square(x, on_step=None):
    if x < 0:
        raise ValueError(f"no square of {x} here")
    for _ in range(2):
        if on_step is not None:
            on_step()
    if on_step is not None:
        on_step("second stage")
    return x * x


def _sleep(s):
    time.sleep(s)
    return s


def test_an_interrupt_cancels_the_pending_tasks_and_ends_the_workers():
    """A KeyboardInterrupt inside forked_pool (as a Ctrl-C raises it) cancels the tasks not
    started, terminates the workers running the others (each would sleep 600 s) and propagates;
    the pool does not wait for its tasks as a plain ``with ProcessPoolExecutor`` does."""
    with pytest.raises(KeyboardInterrupt):
        with forked_pool(2) as pool:
            futs = [pool.submit(_sleep, 600) for _ in range(12)]
            while sum(f.running() for f in futs) < 2:
                time.sleep(0.01)
            procs = list(pool._processes.values())
            raise KeyboardInterrupt
    for proc in procs:
        proc.join(timeout=30)
        assert not proc.is_alive()
    # no task ran to its end: each was cancelled or broke with its terminated worker
    # the pool marks the broken ones from its own thread (a future cancelled before it was
    # notified never counts as done for wait(): wait for the others only)
    wait([f for f in futs if not f.cancelled()], timeout=30)
    assert all(f.done() and (f.cancelled() or f.exception() is not None) for f in futs)
    # the pool hands a task to its call queue (up to workers + EXTRA_QUEUED_CALLS of them) and
    # marks it running before a worker takes it: those and the ones in the workers are past
    # cancelling; every other one is cancelled
    past = len(procs) + (len(procs) + EXTRA_QUEUED_CALLS)
    assert sum(f.cancelled() for f in futs) >= len(futs) - past


@pytest.mark.parametrize("jobs", [1, 2])
def test_a_failing_task_is_a_result_and_the_others_finish(jobs):
    heard = []
    out = run_tasks(_square, {"a": (2,), "b": (-1,), "c": (3,)}, jobs=jobs,
                    progress=lambda event, label: heard.append((event, label)))
    assert list(out) == ["a", "b", "c"] and out["a"] == 4 and out["c"] == 9
    assert isinstance(out["b"], AnalysisError) and not ok(out["b"])
    assert out["b"].error == "ValueError: no square of -1 here"
    for label in "abc":  # started, step, step, phase, done
        mine = [e for e, lab in heard if lab == label]
        assert mine.count("started") == mine.count("done") == 1  # in a pool the worker's events
        assert mine.count("step") == (0 if label == "b" else 2)  # and its result travel apart
        assert mine.count("phase") == (0 if label == "b" else 1)
        if jobs == 1:
            assert mine[0] == "started" and mine[-1] == "done"


def test_results_arrive_before_their_done():
    seen = []
    run_tasks(_square, {"x": (5,)}, jobs=1, on_result=lambda lab, r: seen.append(("result", r)),
              progress=lambda e, lab: seen.append((e, lab)))
    assert seen == [("started", "x"), ("step", "x"), ("step", "x"), ("phase", "x"), ("result", 25), ("done", "x")]


def test_cached_computes_once_then_reads(tmp_path):
    calls = []

    def compute():
        calls.append(1)
        return Layering(1.0, 0.5, 2.0, 0.1, 4.0, 0.2)
    path = tmp_path / "entry.json"
    first, computed = cached(path, "k", compute, Layering.from_json)
    again, computed_again = cached(path, "k", compute, Layering.from_json)
    assert computed and not computed_again and again == first and len(calls) == 1
    cached(path, "k", compute, Layering.from_json, force=True)
    assert len(calls) == 2
    heard = []
    other, computed = cached(path, "another key", compute, Layering.from_json, say=heard.append)
    assert computed and len(calls) == 3 and heard  # an entry of another key is not trusted
    path.write_text(path.read_text().replace("4.0", "5.0"))  # edited: the checksum fails
    _, computed = cached(path, "another key", compute, Layering.from_json, say=heard.append)
    assert computed and len(calls) == 4
    assert cached(None, "k", compute, Layering.from_json)[1] and len(calls) == 5

