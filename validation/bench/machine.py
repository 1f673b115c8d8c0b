"""What every benchmark result carries: the date, the machine, the versions and the BLAS threads.

The machine may be shared: every result records the load average seen when it was taken, and the
BLAS/LAPACK libraries with their thread counts (:func:`blas_info`), so that timings from different
runs can be told apart.
"""
from __future__ import annotations

import datetime
import os
import platform

import numpy as np

from sim.version import code_version


def _now():
    return datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")


def versions() -> dict:
    """Versions of Python, numpy, scipy, numba and of this code (sim.version.code_version)."""
    import numba  # heavy: only when a benchmark asks
    import scipy

    return dict(python=platform.python_version(), numpy=np.__version__, scipy=scipy.__version__,
                numba=numba.__version__, vacfrac=code_version())


def machine_info() -> dict:
    """The machine: platform, CPU, logical CPU count, load average (1, 5, 15 min) now, and the
    thread-count environment variables that change BLAS/LAPACK timings."""
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    try:
        load = [round(v, 2) for v in os.getloadavg()]
    except OSError:
        load = None
    threads = {k: os.environ[k] for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS",
                                          "MKL_NUM_THREADS", "NUMBA_NUM_THREADS")
               if k in os.environ}
    return dict(platform=platform.platform(), cpu=cpu, cpu_count=os.cpu_count(),
                load_average=load, thread_env=threads)


def blas_info() -> list | str:
    """The BLAS/LAPACK libraries loaded and their thread counts (threadpoolctl), or a string
    saying why that is unknown."""
    try:
        from threadpoolctl import threadpool_info
    except ImportError:
        return "unknown (threadpoolctl not installed)"
    return [dict(library=d.get("internal_api"), version=d.get("version"),
                 num_threads=d.get("num_threads"), file=os.path.basename(d.get("filepath", "")))
            for d in threadpool_info() if d.get("user_api") == "blas"]



def header() -> dict:
    """The common head of every benchmark result: date, machine, versions, BLAS threads."""
    return dict(date=_now(), machine=machine_info(), versions=versions(), blas=blas_info())
