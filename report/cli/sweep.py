"""``vacfrac sweep``: a scan of scenes (a SWEEP.toml, see validation.scans.files) on a dask.distributed
cluster, every finished point kept in a store; the table printed (or as JSON) and written as CSV.

Without ``--scheduler`` a LocalCluster on loopback (one single-threaded worker process per core,
or ``--workers N``, N in [1, 4 x the cores]); with it, the workers of an existing cluster (``dask
scheduler`` and ``dask worker`` processes started from the same source). Bad input is refused with
one line naming the flag, field or path and exit code 2 before any work: the file (see
validation.scans.files: fields, at most 10^4 points, a regular file of at most 1 MB), an empty
``--scheduler``, ``--store`` or ``--out``, ``--workers`` out of range or given with
``--scheduler``, a store or output folder that cannot be written, an address that does not answer
as a dask scheduler within ``--timeout`` (nothing there, an HTTP server, a silent or garbling peer,
a dask worker), and an ``--out`` that holds a vacfrac run or another sweep's table of this name.

``--out`` takes the lock of ``vacfrac run`` (``.vacfrac.lock``: a folder in use by a run or by
another sweep's write is refused) and its ownership rule: the sweep's files there (NAME.csv,
NAME.json, NAME-claims.csv, .json) are replaced only when NAME.json is the table of this same
sweep (name and scenes in order), never a run's files or another sweep's table, unless
``--force`` (which also recomputes every point). It is checked before any work and again, under
the lock, when the table is written.

Ctrl-C (SIGINT) stops the sweep with one line and exit code 130, the finished points kept in the
store, naming the command that resumes (the same one); a second Ctrl-C during the shutdown is
ignored. The LocalCluster's workers never see the signal (they are started with it ignored, so
a Ctrl-C in the few seconds of their start is ignored too): they print nothing and are shut down
by this process.
"""
from __future__ import annotations

import contextlib
import json
import logging
import os
import shlex
import signal
import sys
import threading

from report import paths
from report.cli.inputs import INTERRUPTED, InputError, integer, real, writable_folder

#: --workers: a LocalCluster worker is one single-threaded process (numba: one core each; 61 MB
#: idle, 216 MB once it has run an m = 8 point, measured), so more than the cores only share them;
#: up to 4 x the cores is allowed (e.g. to watch a scan interleave) and more is a mistake (100000
#: took 25 s and 472 MB of nannies before failing).
MAX_WORKERS = 4 * (os.cpu_count() or 1)
#: --timeout's default, seconds (its range: (0, 3600])
DEFAULT_TIMEOUT = 5.0


EPILOG = """\
the table: one row per point in the file's order, each with the params of its own point (never
  those of another scan that stored the same scene); points that make one scene (m = 8 and
  m = 8.0) are computed once, a row each; a grid list or [[scenes]] giving one value twice is
  refused. Finished points are kept in the store and reused by any later sweep.
--out: the lock and ownership checks of `vacfrac run`: a folder holding a run, or another
  sweep's NAME.csv/NAME.json/NAME-claims.*, is refused unless --force; this sweep's own files
  (same name, the same scenes in order) are rewritten.
Ctrl-C: exit code 130 and one line; the finished points stay in the store and the same command
  resumes (a second Ctrl-C during the shutdown is ignored).
exit codes: 0 done; 1 points failed (the others stored); 2 bad input, before any work; 130
  interrupted.
"""


def _nonempty(flag):
    """An argparse type: a string that is not empty (an empty path or address is a quoting slip,
    never "the default")."""
    import argparse

    def parse(text):
        if not text.strip():
            raise argparse.ArgumentTypeError(f"is empty; give {flag} or leave the flag out")
        return text
    parse.__name__ = flag
    return parse


def register(sub) -> None:
    import argparse
    p = sub.add_parser("sweep", help="a scan of scenes (SWEEP.toml) on a dask cluster, stored",
                       description=__doc__.split("\n\n")[0].split(": ", 1)[1], epilog=EPILOG,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("sweep_file", metavar="SWEEP.toml",
                   help="the scan: a base scene, a [grid] and/or [[scenes]] (see scans/*.toml); "
                        "at most 10^4 points, each row with the params of its own point")
    p.add_argument("--scheduler", metavar="ADDRESS", default=None,
                   type=_nonempty("a scheduler address"),
                   help="join this dask scheduler (e.g. tcp://127.0.0.1:8786); refused unless it "
                        "answers as one within --timeout; default: start a LocalCluster on "
                        "loopback")
    p.add_argument("--workers", type=integer("worker processes of the LocalCluster, up to 4 x "
                                             "the cores", 1, MAX_WORKERS), default=None,
                   help=f"worker processes of the LocalCluster, in [1, {MAX_WORKERS}] (4 x the "
                        f"cores; default: the number of cores); not with --scheduler")
    p.add_argument("--store", metavar="DIR", default=None, type=_nonempty("a folder"),
                   help="where points and the table are kept (default: the report's cache)")
    p.add_argument("--out", metavar="DIR", default=None, type=_nonempty("a folder"),
                   help="also write the table (NAME.csv, NAME.json) and its claims here; refused "
                        "if it holds a vacfrac run or another sweep's table of this name, unless "
                        "--force")
    p.add_argument("--timeout", type=real("seconds", 0, 3600, lo_open=True), default=DEFAULT_TIMEOUT,
                   help="seconds for the scheduler to answer and its first worker to join, in "
                        f"(0, 3600] (default {DEFAULT_TIMEOUT:g})")
    p.add_argument("--force", action="store_true",
                   help="recompute every point, and replace what --out holds under the sweep's "
                        "file names")
    p.add_argument("--json", action="store_true",
                   help='print {"rows": [...], "n_computed": k, "n_reused": j} (valid JSON: a '
                        'non-finite number would be null)')
    p.set_defaults(func=run)


class _Bar:
    """One progress bar on stderr (tqdm): points done of the total; reused points count at once.
    (dask's own text bar writes to stdout, which --json keeps for the table.)"""

    def __init__(self, name):
        self.name, self.bar, self.done, self.total = name, None, 0, None

    def __call__(self, done, total, point):
        self.done, self.total = done, total
        if self.bar is None:
            try:
                from tqdm import tqdm
            except ImportError:  # a bar is a nicety: go on without one
                self.bar = False
                return
            self.bar = tqdm(total=total, initial=done, desc=self.name, unit="point", file=sys.stderr,
                            dynamic_ncols=True, ascii=not sys.stderr.isatty())
        elif self.bar:
            self.bar.update(done - self.bar.n)

    def close(self):
        if self.bar:
            self.bar.close()
            self.bar = False


def _identity(address, timeout):
    """What the server at ``address`` says it is (its ``identity``: a dict with ``type``), asked
    over dask's own protocol within ``timeout`` seconds; raises whatever a peer that is not a
    dask server makes the exchange raise (a timeout, a closed or garbled stream)."""
    import asyncio

    from distributed.comm import connect

    async def ask():
        comm = await connect(address, timeout=timeout)
        try:
            await comm.write({"op": "identity", "reply": True})
            return await comm.read()
        finally:
            comm.abort()
    return asyncio.run(asyncio.wait_for(ask(), timeout))


def connect(address, timeout):
    """A client of the dask scheduler at ``address`` with at least one worker, or ValueError
    (one line naming --scheduler) within about ``timeout`` seconds: nothing answers, or what
    answers is not a dask scheduler (an HTTP server, a silent peer, garbage, a dask worker)."""
    from distributed import Client
    where = f"--scheduler {address}"
    try:
        who = _identity(address, timeout)
    except (KeyboardInterrupt, SystemExit):
        raise
    except TimeoutError:  # before OSError: asyncio's TimeoutError is one
        raise ValueError(f"{where}: no dask scheduler answered within {timeout:g} s (the port is "
                         f"silent, or a server there is not one); give the address of a "
                         f"`dask scheduler`, or a longer --timeout") from None
    except OSError as exc:
        raise ValueError(f"{where}: no dask scheduler reachable within {timeout:g} s "
                         f"({type(exc).__name__}: {' '.join(str(exc).split())[:200]})") from None
    except BaseException as exc:  # noqa: BLE001 -- a peer can make the exchange fail in any way
        raise ValueError(f"{where}: answers, but not as a dask scheduler ({type(exc).__name__} "
                         f"in the handshake); give the address of a `dask scheduler`") from None
    kind = who.get("type") if isinstance(who, dict) else None
    if kind != "Scheduler":
        raise ValueError(f"{where}: answers as {json.dumps(kind)[:40] if kind else 'something else'}, "
                         f"not as a dask scheduler; give the address of a `dask scheduler`")
    try:
        client = Client(address, timeout=timeout)
    except (OSError, TimeoutError, ValueError, TypeError) as exc:
        raise ValueError(f"{where}: no dask scheduler reachable within "
                         f"{timeout:g} s ({type(exc).__name__}: {exc})") from None
    try:
        client.wait_for_workers(1, timeout=timeout)
    except (OSError, TimeoutError) as exc:
        client.close()
        raise ValueError(f"{where}: no worker joined within {timeout:g} s "
                         f"({type(exc).__name__})") from None
    return client


def _local_cluster(n):
    """A LocalCluster of ``n`` single-threaded worker processes on loopback, started with SIGINT
    ignored: its worker processes inherit that (an ignored signal stays ignored across exec, and
    Python keeps it so), so a Ctrl-C, which a terminal sends to the whole process group, reaches
    this process alone, which shuts them down; they print nothing. (A blocked signal mask is not
    inherited by multiprocessing's children, measured: so the few seconds of the start ignore a
    Ctrl-C.)"""
    from distributed import LocalCluster
    main = threading.current_thread() is threading.main_thread()
    old = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None
    try:
        # no memory limit: a large sweep needs what it needs (Scene.check_memory refused the ones
        # that cannot fit), and a nanny killing it at a fraction of the machine would retry forever
        return LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                            dashboard_address="127.0.0.1:0", memory_limit=0,
                            silence_logs=logging.ERROR)
    except Exception as exc:  # noqa: BLE001 -- ports, processes: the machine's, not the input's
        raise OSError(f"could not start a LocalCluster of {n} workers: {exc}") from None
    finally:
        if main:
            signal.signal(signal.SIGINT, old)


def _dashboard(client) -> str:
    import importlib.util
    port = (client.scheduler_info().get("services") or {}).get("dashboard")
    if port is None or importlib.util.find_spec("bokeh") is None:  # without bokeh it is a stub page
        return "no dashboard (bokeh is not installed)"
    host = client.scheduler.address.split("://")[-1].rsplit(":", 1)[0]
    return f"dashboard http://{host}:{port}/status"


def resume_command(args) -> str:
    """The command as given (the flags that were set): run again, it reuses every stored point."""
    words = ["vacfrac", "sweep", args.sweep_file]
    for flag in ("scheduler", "workers", "store", "out"):
        if getattr(args, flag) is not None:
            words += [f"--{flag}", str(getattr(args, flag))]
    words += [] if args.timeout == DEFAULT_TIMEOUT else ["--timeout", f"{args.timeout:g}"]
    words += ["--force"] * args.force + ["--json"] * args.json
    return shlex.join(words)


class _Shutdown:
    """While held: the first SIGINT raises KeyboardInterrupt, and from then on SIGINT is ignored,
    so a second Ctrl-C cannot cut the cluster's shutdown short (and print a traceback). Inside
    :meth:`deferred` (short calls into dask's client: a KeyboardInterrupt inside
    ``distributed.utils.sync`` just begun makes dask log a NameError traceback) the first SIGINT
    is held and raised on leaving it. The previous handler is restored on exit. Off the main
    thread (no signals there) it does nothing."""

    def __enter__(self):
        self.old, self.defer, self.pending = None, False, False
        if threading.current_thread() is threading.main_thread():
            self.old = signal.signal(signal.SIGINT, self._first)
        return self

    def _first(self, signum, frame):
        if self.defer:
            self.pending = True
            return
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        raise KeyboardInterrupt

    @contextlib.contextmanager
    def deferred(self):
        self.defer = True
        try:
            yield
        finally:
            self.defer = False
        if self.pending:
            self._first(signal.SIGINT, None)

    def __exit__(self, *exc):
        if self.old is not None:
            signal.signal(signal.SIGINT, self.old)
        return False


def _check_out(out, sweep, force):
    """Refuse (InputError naming --out) an output folder that holds a run or another sweep's
    table under this sweep's names (validation.scans.table.table_folder_conflict), unless ``force``."""
    from validation.scans.table import table_folder_conflict
    why = None if force else table_folder_conflict(out, sweep)
    if why:
        raise InputError(f"--out: {why}; give another --out, or add --force to replace them "
                         f"(it also recomputes every point)")


def run(args) -> int:
    from validation.scans.store import PointStore
    store = PointStore(args.store or paths.DEFAULT_CACHE)
    bar = _Bar(None)
    with _Shutdown() as sigint:
        try:
            return _sweep(args, store, bar, sigint)
        except KeyboardInterrupt:
            bar.close()
            done = "" if bar.total is None else f" ({bar.done} of {bar.total} points done)"
            again = ("runs it again (without --force it resumes from the stored points)"
                     if args.force else "resumes, reusing them")
            print(f"error: interrupted{done}; finished points are kept in the store "
                  f"{store.folder}: `{resume_command(args)}` {again}", file=sys.stderr)
            return INTERRUPTED


def _sweep(args, store, bar, sigint) -> int:
    from pathlib import Path

    from sim.store.run_folder import FolderLock, RunFolderError
    from validation.record import json_text
    from validation.scans.files import load_scan
    from validation.scans.runner import ScanError, run_scan
    sweep = load_scan(args.sweep_file)  # refusals are ValueErrors: one line, exit 2 (inputs.guarded)
    if args.scheduler is not None and args.workers is not None:
        raise InputError("--workers sets the LocalCluster's size; with --scheduler the cluster's "
                         "own workers run the points: give one or the other")
    writable_folder(store.folder, "--store")
    if args.out is not None:
        writable_folder(args.out, "--out")
        if Path(args.out).is_dir():
            try:
                with FolderLock(args.out):  # refused if a run or another sweep's write holds it
                    _check_out(args.out, sweep, args.force)
            except RunFolderError as exc:
                raise InputError(f"--out: {exc}") from None
    bar.name = sweep.name
    client = cluster = None
    try:
        if args.scheduler is not None:
            client, what = connect(args.scheduler, args.timeout), f"the cluster at {args.scheduler}"
        with sigint.deferred():  # short calls into the client: a Ctrl-C waits for their end
            if client is None:
                from distributed import Client
                n = args.workers or os.cpu_count() or 1
                what = f"a LocalCluster of {n} worker process(es)"
                cluster = _local_cluster(n)
                client = Client(cluster)
            n_workers, dashboard = len(client.scheduler_info()["workers"]), _dashboard(client)
        n_distinct = len({p.scene.key() for p in sweep.points})
        print(f"sweep {sweep.name}: {len(sweep.points)} points ({n_distinct} distinct) on {what} "
              f"(scheduler {client.scheduler.address}, {n_workers} workers); {dashboard}; "
              f"store {store.folder}", file=sys.stderr)
        try:
            table = run_scan(sweep, store.folder, client=client, force=args.force, progress=bar,
                             warn=lambda text: print(f"warning: {text}", file=sys.stderr))
        except ScanError as exc:  # work that ran and failed: exit 1
            bar.close()
            print(f"error: {exc}", file=sys.stderr)
            return 1
    finally:  # a Ctrl-C here is ignored (_Shutdown): the cluster always closes
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
    bar.close()
    from validation.scans.claims import scan_claims
    claims = scan_claims(table, **sweep.claim) if sweep.claim else None
    path = store.write_table(table, claims)
    if args.out is not None:
        try:
            with FolderLock(args.out):  # as a run holds it; checked again: it may have changed
                _check_out(args.out, sweep, args.force)
                path = store.write_table(table, claims, folder=args.out)
        except ValueError as exc:
            print(f"error: {' '.join(str(exc).split())}; the table is in the store: {path}",
                  file=sys.stderr)
            return 1
    if args.json:
        print(json_text(table.summary()))
        return 0
    print(f"{'point':48s} {'eps_split':>10s} {'eps_vanish':>10s} {'wall_s':>8s}")
    for r in table.rows:
        label = " ".join([r.name] + [f"{k}={json.dumps(v)}" for k, v in r.params.items()
                                     if k not in ("name", "base")])
        pct = [("-" if r.event(k) is None else f"{100 * r.event(k).value:.3f} %")
               for k in ("eps_split", "eps_vanish")]
        print(f"{label[:48]:48s} {pct[0]:>10s} {pct[1]:>10s} {r.wall_s:8.2f}")
    for c in claims or ():
        print(f"{c['verdict']:8s} {c['claim']}: {c['suite']} ({c['bracket_or_error']})")
    print(f"{table.n_computed} computed, {table.n_reused} reused; table {path}")
    return 0
