"""The peers across sizes: the suite against the fastest converging peer setting at m = 20, 100
and 317 (``vacfrac bench sizes`` -> peers-sizes.json), and how each one's cost grows with N."""
from __future__ import annotations

import json
from pathlib import Path

from ..records import PeersResult, PeersSizes, read_bench
from ..suite.scaling import loglog_fit

#: the suite's whole verified sweep should be at least this many times faster than the fastest
#: converging peer setting, at every size
TARGET_RATIO = 10.0
#: the sizes and sweeps the comparison across sizes uses: (m, strain_max) of one-point scenes
SIZE_SWEEPS = ((20, 0.10), (100, 0.03), (317, 0.01))


def peers_file_name(m, strain_max) -> str:
    """The file ``vacfrac bench peers`` writes: peers.json for the main sweep (m = 20, 0-10 %),
    else peers-mM-Epct.json."""
    if m in (None, 20) and strain_max == 0.10:
        return "peers.json"
    return f"peers-m{m}-{100 * strain_max:g}pct.json"


def size_summary_from(folder, sweeps=SIZE_SWEEPS):
    """:func:`size_summary` of the peers files of ``sweeps`` in ``folder`` that exist (read as
    records). Returns (PeersSizes or None when fewer than one file, the names missing)."""
    records, missing = [], []
    for m, eps in sweeps:
        path = Path(folder) / peers_file_name(m, eps)
        rec = read_bench(json.loads(path.read_text(encoding="utf-8"))) if path.is_file() else None
        if isinstance(rec, PeersResult):
            records.append(rec)
        else:
            missing.append(path.name)
    return (size_summary(records) if records else None), missing


def size_summary(records) -> PeersSizes:
    """The comparison across sizes from :func:`peers_benchmark` records (PeersResult, one per m):
    per size N, the sweep, the suite's median time, the fastest converging peer setting and its
    time, their ratio against TARGET_RATIO; and how the cost per push grows with N (least-squares
    exponent of log(wall / pushes) on log N, suite and fastest peer, over the sizes given)."""
    rows = []
    for d in sorted(records, key=lambda d: d.n_particles):
        su, f = d.suite, d.fastest_peer
        ratio = None if f is None else f["wall_s_median"] / su["wall_s_median"]
        rows.append(dict(m=d.scene["m"], N=d.n_particles, strain_max=d.scene["strain_max"],
                         pushes=su["steps"], suite_s=su["wall_s_median"], peer=None if f is None else f["label"],
                         peer_s=None if f is None else f["wall_s_median"], ratio=ratio,
                         target=TARGET_RATIO, met=None if ratio is None else bool(ratio >= TARGET_RATIO),
                         load_average=d.machine.get("load_average")))
    fits = {}
    for key in ("suite_s", "peer_s"):
        pts = [(r["N"], r[key] / r["pushes"]) for r in rows if r[key] is not None]
        if len(pts) >= 2:
            fit = loglog_fit([p[0] for p in pts], [p[1] for p in pts])
            fits[key.replace("_s", "_per_push")] = dict(exponent=fit["exponent"],
                                                         sizes=[int(p[0]) for p in pts])
    return PeersSizes(benchmark="peers_sizes", target_ratio=TARGET_RATIO, rows=rows, fits=fits)
