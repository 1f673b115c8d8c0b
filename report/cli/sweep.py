"""``vacfrac sweep``: a scan of scenes (a SWEEP.toml, see validation.scan) on a dask.distributed
cluster, every finished point kept in a store; the table printed (or as JSON) and written as CSV.

Without ``--scheduler`` a LocalCluster on loopback (one single-threaded worker process per core,
or ``--workers N``); with it, the workers of an existing cluster (``dask scheduler`` and
``dask worker`` processes started from the same source). Bad input (the file, the store, an
unreachable scheduler) is refused with one line and exit code 2 before any work.
"""
from __future__ import annotations

import json
import logging
import os
import sys


def register(sub) -> None:
    from report.cli.inputs import integer, real
    p = sub.add_parser("sweep", help="a scan of scenes (SWEEP.toml) on a dask cluster, stored")
    p.add_argument("sweep_file", metavar="SWEEP.toml",
                   help="the scan: a base scene, a [grid] and/or [[scenes]] (see scans/*.toml)")
    p.add_argument("--scheduler", metavar="ADDRESS", default=None,
                   help="join this dask scheduler (e.g. tcp://127.0.0.1:8786); default: start a "
                        "LocalCluster on loopback")
    p.add_argument("--workers", type=integer("worker processes", 1), default=None,
                   help="worker processes of the LocalCluster, >= 1 (default: the number of cores)")
    p.add_argument("--store", metavar="DIR", default=None,
                   help="where points and the table are kept (default: the report's cache)")
    p.add_argument("--out", metavar="DIR", default=None,
                   help="also write the table (NAME.csv, NAME.json) and its claims here")
    p.add_argument("--timeout", type=real("seconds", 0, 3600, lo_open=True), default=5.0,
                   help="seconds to reach the scheduler and its first worker, in (0, 3600] "
                        "(default 5)")
    p.add_argument("--force", action="store_true", help="recompute every point")
    p.add_argument("--json", action="store_true",
                   help='print {"rows": [...], "n_computed": k, "n_reused": j}')
    p.set_defaults(func=run)


class _Bar:
    """One progress bar on stderr (tqdm): points done of the total; reused points count at once.
    (dask's own text bar writes to stdout, which --json keeps for the table.)"""

    def __init__(self, name):
        self.name, self.bar = name, None

    def __call__(self, done, total, point):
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


def connect(address, timeout):
    """A client of the dask scheduler at ``address`` with at least one worker, or ValueError
    (one line naming --scheduler) within about ``timeout`` seconds."""
    from distributed import Client
    try:
        client = Client(address, timeout=timeout)
    except (OSError, TimeoutError, ValueError, TypeError) as exc:
        raise ValueError(f"--scheduler {address}: no dask scheduler reachable within "
                         f"{timeout:g} s ({type(exc).__name__}: {exc})") from None
    try:
        client.wait_for_workers(1, timeout=timeout)
    except (OSError, TimeoutError) as exc:
        client.close()
        raise ValueError(f"--scheduler {address}: no worker joined within {timeout:g} s "
                         f"({type(exc).__name__})") from None
    return client


def _cluster(args):
    """(client, cluster or None, description) or raise ValueError naming the option."""
    from distributed import Client, LocalCluster
    if args.scheduler:
        return connect(args.scheduler, args.timeout), None, f"the cluster at {args.scheduler}"
    n = args.workers or os.cpu_count() or 1
    # no memory limit: a large sweep needs what it needs (Scene.check_memory refused the ones
    # that cannot fit), and a nanny killing it at a fraction of the machine would retry it forever
    try:
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                               dashboard_address="127.0.0.1:0", memory_limit=0,
                               silence_logs=logging.ERROR)
    except Exception as exc:  # noqa: BLE001 -- ports, processes: the machine's, not the input's
        raise OSError(f"could not start a LocalCluster of {n} workers: {exc}") from None
    return Client(cluster), cluster, f"a LocalCluster of {n} worker process(es)"


def _dashboard(client) -> str:
    import importlib.util
    port = (client.scheduler_info().get("services") or {}).get("dashboard")
    if port is None or importlib.util.find_spec("bokeh") is None:  # without bokeh it is a stub page
        return "no dashboard (bokeh is not installed)"
    host = client.scheduler.address.split("://")[-1].rsplit(":", 1)[0]
    return f"dashboard http://{host}:{port}/status"


def run(args) -> int:
    from report.cli.inputs import writable_folder
    from validation.paths import DEFAULT_CACHE
    from validation.scan import PointStore, ScanError, load_sweep, run_scan
    sweep = load_sweep(args.sweep_file)  # refusals are ValueErrors: one line, exit 2 (inputs.guarded)
    store = PointStore(args.store or DEFAULT_CACHE)
    writable_folder(store.folder, "--store")
    if args.out:
        writable_folder(args.out, "--out")
    client, cluster, what = _cluster(args)
    n_distinct = len({p.scene.key() for p in sweep.points})
    print(f"sweep {sweep.name}: {len(sweep.points)} points ({n_distinct} distinct) on {what} "
          f"(scheduler {client.scheduler.address}, {len(client.scheduler_info()['workers'])} "
          f"workers); {_dashboard(client)}; store {store.folder}", file=sys.stderr)
    bar = _Bar(sweep.name)
    try:
        table = run_scan(sweep, store.folder, client=client, force=args.force, progress=bar,
                         warn=lambda text: print(f"warning: {text}", file=sys.stderr))
    except ScanError as exc:  # work that ran and failed: exit 1
        bar.close()
        print(f"error: {exc}", file=sys.stderr)
        return 1
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    bar.close()
    from validation.scan_claims import scan_claims
    claims = scan_claims(table, **sweep.claim) if sweep.claim else None
    path = store.write_table(table, claims)
    if args.out:
        path = store.write_table(table, claims, folder=args.out)
    if args.json:
        print(json.dumps(table.to_json()))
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
