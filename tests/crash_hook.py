"""``vacfrac`` with a pause inside one checkpoint write, for tests/test_crash.py to kill it there.

    python tests/crash_hook.py SAVE WHERE MARKER -- ARGS...

runs ``vacfrac ARGS`` (``report.cli.main``); during the SAVE-th call of ``Checkpoint.save``
(1: the first), at the first checkpoint write of kind WHERE (``write``: a write of bytes to a
checkpoint file or its temporary file, of which only the first half is written; ``replace``: the
rename of a temporary file onto the checkpoint, not done) it writes its pid to MARKER and waits
to be killed. Test code only: nothing in the suite knows of it. It hooks ``os.write`` and
``os.replace`` and the save method of ``sim.store.checkpoint.Checkpoint``, so it runs this version's code and
an older one's alike (an older version renamed a temporary file over checkpoint.npz at every
save). Linux: the path of a written descriptor is read from /proc/self/fd.
"""
import os
import sys
import time
from pathlib import Path


def _is_checkpoint(path) -> bool:
    return Path(str(path)).name.startswith(("checkpoint.", ".checkpoint."))


def main(argv) -> int:
    save_no, where, marker = int(argv[0]), argv[1], Path(argv[2])
    assert where in ("write", "replace") and argv[3] == "--"
    import sim.store.checkpoint as store
    armed, count = [False], [0]
    real_save, real_write, real_replace = store.Checkpoint.save, os.write, os.replace

    def pause():
        marker.write_text(str(os.getpid()))
        while True:
            time.sleep(60)

    def save(self, state):
        count[0] += 1
        armed[0] = count[0] == save_no
        try:
            return real_save(self, state)
        finally:
            armed[0] = False

    def write(fd, data):
        if armed[0] and where == "write":
            try:
                path = os.readlink(f"/proc/self/fd/{fd}")
            except OSError:
                path = ""
            if _is_checkpoint(path):
                view = memoryview(data).cast("B")
                real_write(fd, view[: len(view) // 2])
                pause()
        return real_write(fd, data)

    def replace(src, dst, **kw):
        if armed[0] and where == "replace" and _is_checkpoint(dst):
            pause()
        return real_replace(src, dst, **kw)

    store.Checkpoint.save, os.write, os.replace = save, write, replace
    from report.cli import main as vacfrac
    return vacfrac(argv[4:])


if __name__ == "__main__":
    # run as a script, Python puts tests/ first on the path, whose folders sim/, validation/, ...
    # are the tests' own: the repository's root goes there instead
    sys.path[0] = str(Path(__file__).resolve().parent.parent)
    sys.exit(main(sys.argv[1:]))
