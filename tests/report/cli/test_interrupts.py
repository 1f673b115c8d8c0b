"""Ctrl-C and SIGTERM with real signals to real subprocesses: exit code 130, one line naming the
command that resumes the interrupted one, never a traceback, however many signals arrive and
whenever they arrive (report.cli.interrupts); a second signal while the first is being handled
(a pool shutting down) stops at once; no worker process outlives the command."""
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from report.cli import parser
from report.cli.interrupts import command_line, interrupted_line
from tests import REPO

pytestmark = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc (Linux)")

VACFRAC = [sys.executable, "-m", "report.cli"]
HANG_GUARD = 120.0  # s: a command that has not exited by then is hung (the failure this prevents)


def _children(pid) -> list[int]:
    """Processes whose parent is ``pid``."""
    out = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                stat = (d / "stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                out.append(int(d.name))
    return out


def _group_alive(pgid) -> bool:
    try:
        os.killpg(pgid, 0)
    except ProcessLookupError:
        return False
    for d in Path("/proc").iterdir():  # zombies still answer killpg: look for a live member
        if d.name.isdigit():
            try:
                fields = (d / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[2]) == pgid and fields[0] != "Z":
                return True
    return False


def _start(argv, **kw):
    """A command in a session of its own (so that the test can signal its process group, as a
    terminal's Ctrl-C does)."""
    return subprocess.Popen(argv, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True, **kw)


def _wait_for(cond, what, timeout=HANG_GUARD):
    t0 = time.monotonic()
    while not cond():
        if time.monotonic() - t0 > timeout:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.05)


def _finish(proc):
    """(exit code, stderr) of a signalled command; fails if it hangs or leaves processes."""
    try:
        _, err = proc.communicate(timeout=HANG_GUARD)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        raise AssertionError("the command hung after the interrupt") from None
    _wait_for(lambda: not _group_alive(proc.pid), "the command's worker processes to end", 30.0)
    return proc.returncode, err


def _one_interrupted_line(err) -> str:
    assert "Traceback" not in err, err
    lines = [ln for ln in err.splitlines() if "interrupted" in ln]
    assert len(lines) == 1, err
    assert lines[0].startswith("error: interrupted; "), lines[0]
    return lines[0]


@pytest.mark.parametrize("first, gap", [(signal.SIGINT, None), (signal.SIGINT, 0.05),
                                        (signal.SIGTERM, 0.5)],
                         ids=["one Ctrl-C", "SIGINT twice", "SIGTERM then SIGINT"])
def test_report_interrupted_while_its_pool_works(tmp_path, first, gap):
    """A real ``vacfrac report --quick`` whose pool is computing scenes gets a first signal (alone:
    it must be enough, workers included) and, while it handles it, Ctrl-C: exit 130, the one line names ``vacfrac report`` with its own
    flags as the command that resumes, no traceback from it or any worker, no worker left."""
    argv = ["report", "--quick", "--out", str(tmp_path / "out"), "--cache-dir", str(tmp_path / "c")]
    proc = _start(VACFRAC + argv)
    _wait_for(lambda: proc.poll() is not None or len(_children(proc.pid)) >= 2, "the pool's workers")
    assert proc.poll() is None, proc.communicate()
    os.killpg(proc.pid, first)
    if gap is not None:
        time.sleep(gap)
        try:
            os.killpg(proc.pid, signal.SIGINT)
        except ProcessLookupError:  # already gone: the first one was enough
            pass
    rc, err = _finish(proc)
    line = _one_interrupted_line(err)
    assert rc == 130, err
    assert f"`vacfrac report --quick --out {tmp_path / 'out'} --cache-dir {tmp_path / 'c'}` resumes" in line
    assert "vacfrac run" not in line


def test_run_interrupted_twice_then_resumed(tmp_path):
    """A real ``vacfrac run`` (8000 pushes of m = 4) gets Ctrl-C twice in a row while it sweeps:
    exit 130, the line names the same command (without --force) as the one that resumes; run
    again, it resumes from the checkpoint and finishes the sweep."""
    scene = tmp_path / "s.toml"
    scene.write_text("m = 4\nn = 3\nstrain_step = 1e-5\nstrain_max = 0.08\nstop = \"strain_max\"\n")
    out = tmp_path / "run"
    argv = ["run", str(scene), "--out", str(out), "--quiet", "--force"]
    proc = _start(VACFRAC + argv)
    _wait_for(lambda: proc.poll() is not None or any(out.glob("checkpoint*")), "a checkpoint")
    assert proc.poll() is None, proc.communicate()
    os.killpg(proc.pid, signal.SIGINT)
    time.sleep(0.02)
    try:
        os.killpg(proc.pid, signal.SIGINT)
    except ProcessLookupError:
        pass
    rc, err = _finish(proc)
    line = _one_interrupted_line(err)
    assert rc == 130, err
    resume = f"vacfrac run {scene} --out {out} --quiet"
    assert f"`{resume}` resumes from the checkpoint" in line
    done = subprocess.run(VACFRAC + resume.split()[1:] + ["--json"], cwd=REPO, capture_output=True,
                          text=True, timeout=HANG_GUARD)
    assert done.returncode == 0, done.stderr
    assert '"n_steps": 8000' in done.stdout and '"finished": true' in done.stdout


SLOW_SHUTDOWN = textwrap.dedent("""
    import concurrent.futures as cf, multiprocessing, sys, time
    from argparse import Namespace
    from report.cli.inputs import guarded
    from report.cli.interrupts import resumes

    def task(k):
        time.sleep(60)

    def command(args):
        ctx = multiprocessing.get_context("fork")
        with cf.ProcessPoolExecutor(2, mp_context=ctx) as pool:
            futs = [pool.submit(task, k) for k in range(8)]
            try:  # "ready" inside: a signal right after it still unwinds through the finally
                print("ready", flush=True)
                cf.wait(futs)
            finally:  # a shutdown that takes long: the second signal arrives here
                print("unwinding", flush=True)
                time.sleep(60)

    args = Namespace(command="demo", argv=["demo", "--force", "x"], resume=resumes("from its cache"))
    sys.exit(guarded(command, args))
""")


def test_a_second_signal_during_a_slow_shutdown_stops_at_once(tmp_path):
    """The first Ctrl-C unwinds into a shutdown that would take a minute; the second one, sent
    while it runs, ends the command at once: exit 130, one line (the command without --force),
    no traceback from it or its forked pool workers, none of which is left."""
    script = tmp_path / "demo.py"
    script.write_text(SLOW_SHUTDOWN)
    env = dict(os.environ, PYTHONPATH=str(REPO))
    proc = _start([sys.executable, str(script)], env=env)
    assert proc.stdout.readline().strip() == "ready"
    _wait_for(lambda: len(_children(proc.pid)) >= 2, "the pool's workers")
    os.killpg(proc.pid, signal.SIGINT)
    assert proc.stdout.readline().strip() == "unwinding"
    t0 = time.monotonic()
    os.killpg(proc.pid, signal.SIGINT)
    rc, err = _finish(proc)
    assert time.monotonic() - t0 < 30  # a hang guard: the shutdown alone takes 60 s
    line = _one_interrupted_line(err)
    assert rc == 130, err
    assert line == "error: interrupted; `vacfrac demo x` resumes from its cache"


def test_every_command_names_what_resumes_it():
    """Each command and bench subcommand sets its resume line (none falls back to the generic
    one, except vacfrac sweep until it sets its own), and the line carries the command as typed."""
    from argparse import _SubParsersAction
    p = parser()
    seen = {}

    def walk(ap, name):
        subs = [a for a in ap._actions if isinstance(a, _SubParsersAction)]
        if not subs:
            seen[name] = ap.get_default("resume")
        for a in subs:
            for key, child in a.choices.items():
                walk(child, f"{name} {key}".strip())
    walk(p, "")
    missing = sorted(k for k, v in seen.items() if v is None and k != "sweep")
    assert not missing, missing
    args = p.parse_args(["run", "--scene", "one-point", "--m", "8", "--force"])
    args.argv = ["run", "--scene", "one-point", "--m", "8", "--force"]
    assert interrupted_line(args) == ("interrupted; `vacfrac run --scene one-point --m 8` resumes "
                                      "from the checkpoint of its last finished step")
    args = p.parse_args(["bench", "costs", "--max-m", "20"])
    args.argv = ["bench", "costs", "--max-m", "20"]
    assert interrupted_line(args) == ("interrupted; nothing was written; `vacfrac bench costs --max-m 20` "
                                      "starts again")


def test_command_line_drops_force_and_its_abbreviations():
    from argparse import Namespace
    for force in ("--force", "--forc", "--for", "--f"):
        args = Namespace(argv=["report", force, "--out", "a b"])
        assert command_line(args, drop_force=True) == "vacfrac report --out 'a b'"
        assert command_line(args) == f"vacfrac report {force} --out 'a b'"
    assert command_line(Namespace(argv=["report", "--", "--fast"]), drop_force=True) == "vacfrac report -- --fast"


def test_a_signal_landing_where_python_would_swallow_it_is_delivered_again(monkeypatch):
    """A KeyboardInterrupt raised in a finalizer or in a hook of os.fork (logging's lock release,
    where a Ctrl-C once landed while the report's pool forked) is lost with an "Exception ignored"
    traceback: there the handler raises nothing and sends the signal again, 50 ms later."""
    from argparse import Namespace

    import report.cli.interrupts as it

    def __del__():
        return sys._getframe()

    def _releaseLock():
        return sys._getframe()

    def plain():
        return sys._getframe()
    assert it.swallowing(__del__()) and it.swallowing(_releaseLock()) and not it.swallowing(plain())
    sent = []
    monkeypatch.setattr(it, "_resend", lambda signum: sent.append(signum))
    stop = it.Interrupts(Namespace(argv=["demo"]))
    stop._handle(signal.SIGINT, __del__())  # deferred: no KeyboardInterrupt here
    _wait_for(lambda: sent == [signal.SIGINT], "the signal sent again", 5.0)
    assert stop.signals == 0
    with pytest.raises(KeyboardInterrupt):
        stop._handle(signal.SIGINT, plain())
    assert stop.signals == 1


OWN_LINE = textwrap.dedent("""
    import sys, time
    from argparse import Namespace
    from report.cli.inputs import guarded

    def command(args):  # handles the interrupt itself and says so, as vacfrac sweep does
        try:
            print("ready", flush=True)
            time.sleep(60)
        except KeyboardInterrupt:
            print("error: interrupted; the command's own line", file=sys.stderr)
            return 130

    sys.exit(guarded(command, Namespace(command="demo", argv=["demo"])))
""")


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_a_command_that_handles_the_signal_itself_keeps_its_own_line(tmp_path, sig):
    script = tmp_path / "own.py"
    script.write_text(OWN_LINE)
    proc = _start([sys.executable, str(script)], env=dict(os.environ, PYTHONPATH=str(REPO)))
    assert proc.stdout.readline().strip() == "ready"
    os.killpg(proc.pid, sig)
    rc, err = _finish(proc)
    assert rc == 130 and _one_interrupted_line(err) == "error: interrupted; the command's own line"
