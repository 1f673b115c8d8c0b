"""The report's progress line (tqdm): scenes done of the total, how many have started and which are
running, with the elapsed time ticking from the first second (the clock is redrawn on every event
of :func:`validation.paper.scenes.compute_scenes`, which ticks twice a second; at most every 0.5 s on a
terminal, every 30 s into a file)."""
from __future__ import annotations

import sys

from tqdm import tqdm


class SceneProgress:
    """``progress(event, label)`` for ``compute_scenes``: a tqdm bar over the distinct scenes."""

    def __init__(self, total: int, stream=None):
        stream = stream if stream is not None else sys.stderr
        tty = hasattr(stream, "isatty") and stream.isatty()
        self.started, self.running, self.steps = 0, {}, 0
        self.bar = tqdm(total=total, file=stream, desc="report", unit="scene", dynamic_ncols=True,
                        mininterval=0.5 if tty else 30.0, ascii=not tty,
                        postfix="0 started",
                        bar_format="{desc} {bar} {n_fmt}/{total_fmt} scenes done{postfix} [{elapsed} elapsed]")

    def _show(self):
        running = ", ".join(f"{lab} ({n} pushes)" for lab, n in self.running.items())
        self.bar.set_postfix_str(f"{self.started} started" + (f"; running {running}" if running else ""),
                                 refresh=False)

    def __call__(self, event: str, label) -> None:
        if event == "started":
            self.started += 1
            self.running[label] = 0
        elif event == "step" and label in self.running:
            self.running[label] += 1
        elif event == "done":
            self.running.pop(label, None)
        self._show()
        self.bar.update(1 if event == "done" else 0)     # redrawn at most every mininterval

    def close(self) -> None:
        self._show()
        self.bar.close()
