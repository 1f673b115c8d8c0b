"""The report's progress display (report.progress): one phase after the other, each named; the
scene bar counts expected work (weights), not scenes; plain text, one line per event at most every
30 s and never a blank line, when stderr is not a terminal or a terminal of no width."""
import io
import os

from report.build import PHASES, scene_weights
from report.progress import PLAIN_INTERVAL_S, BuildProgress, PhaseProgress, _columns
from sim.scene import named_scene


class Clock:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


def test_weighted_bar_counts_expected_work_not_scenes():
    """Two scenes of weights 9 and 1: the heavy one done is 90 % of the work, 1 of 2 scenes."""
    bar = PhaseProgress("scenes", 2, "scenes", io.StringIO(), plain=True,
                        weights={"big": 9.0, "small": 1.0})
    bar("started", "big")
    bar("started", "small")
    assert bar.fraction() == 0.0
    bar("done", "big")
    assert bar.fraction() == 0.9 and bar.status().startswith("1/2 scenes done, 2 started")
    bar("done", "small")
    assert bar.fraction() == 1.0


def test_plain_text_names_each_phase_and_what_runs():
    """Plain text: a line when a phase starts, one per PLAIN_INTERVAL_S while it runs (naming
    the running scenes, their pushes and the bisections), one when it ends; the phases numbered
    in order; no empty line, no carriage return."""
    out, clock = io.StringIO(), Clock()
    show = BuildProgress(PHASES, out, clock=clock)
    assert show.plain  # a StringIO is no terminal
    bar = show.tasks("scenes", 1, "scenes", {"one-point": 1.0})
    bar("started", "one-point")
    for _ in range(50):
        bar("step", "one-point")  # quiet: within the interval
    clock.t = PLAIN_INTERVAL_S + 1
    bar("phase", "one-point")
    bar("done", "one-point")
    show.step("stress", "m = 14")
    clock.t += 5
    show.tasks("branch study", 2, "tasks", pushes=False)("started", "branches-perfect")
    show.step("figures")
    show.close()
    lines = out.getvalue().split("\n")
    assert lines[-1] == "" and "" not in lines[:-1] and "\r" not in out.getvalue()
    text = lines[:-1]
    assert len(text) == 9, text
    assert text[0].startswith("report: [1/5] scenes: 0% of the expected work, 0/1 scenes done")
    assert "running one-point (50 pushes, bisecting)" in text[1]
    assert text[2] == "report: [1/5] scenes done: 1/1 scenes in 0:31"
    assert text[3] == "report: [2/5] stress: m = 14 ..." and text[4] == "report: [2/5] stress done after 0:05"
    assert text[5].startswith("report: [3/5] branch study: 0% of the expected work, 0/2 tasks")
    assert text[6] == "report: [3/5] branch study done: 0/2 tasks in 0:00"
    assert text[7] == "report: [4/5] figures ..." and text[8].startswith("report: [4/5] figures done")


def test_a_terminal_of_no_width_gets_plain_text():
    """A pty of 0 columns (as a fresh openpty has) is no place for a bar: plain text."""
    master, slave = os.openpty()
    try:
        with os.fdopen(slave, "w", closefd=False) as tty:
            assert tty.isatty() and _columns(tty) == 0
            assert BuildProgress(PHASES, tty).plain
    finally:
        os.close(master)
        os.close(slave)


def test_scene_weights_from_the_previous_build_or_the_estimate():
    """The previous build's seconds when it timed every task, else the cost estimate, which
    ranks a bigger scene and the steepest descent above a small Newton scene."""
    scenes = {"a": named_scene("one-point", m=6), "a-again": named_scene("one-point", m=6),
              "b": named_scene("one-point", m=12), "c": named_scene("one-point", m=6, minimizer="sd")}
    est = scene_weights(scenes, None)
    assert set(est) == {"a", "b", "c"}  # a task per scene key, named by its first label
    assert est["b"] > est["a"] and est["c"] > est["a"]
    assert scene_weights(scenes, {"scene_s": {"a": 2.0, "b": 5.0, "c": 1.0}}) == {"a": 2.0, "b": 5.0, "c": 1.0}
    assert scene_weights(scenes, {"scene_s": {"a": 2.0, "b": None, "c": 1.0}}) == est


def test_a_stopped_build_says_stopped_not_done():
    """An interrupt in a phase: its last line says it stopped, with what was done."""
    out = io.StringIO()
    show = BuildProgress(PHASES, out, clock=Clock())
    show.tasks("scenes", 62, "scenes")("started", "one-point")
    show.close(finished=False)
    assert out.getvalue().splitlines()[-1] == "report: [1/5] scenes stopped: 0/62 scenes done in 0:00"
    show.step("figures")
    show.close(finished=False)
    assert out.getvalue().splitlines()[-1] == "report: [4/5] figures stopped after 0:00"
