"""The sweep benchmark: wall time of one scene's whole quasi-static sweep (``vacfrac bench sweep``).

Timings are wall-clock seconds (``time.perf_counter``) of work done in this process after the
numba kernels are compiled (loaded from the on-disk cache or compiled by a warm-up run), so they
measure the computation, not compilation.

Definitions

eps_vanish
    the strain of the first recorded step whose energy is below the previous step's
    (:func:`sim.protocol.energy_drops`: energy falls while the piston goes down only at a
    rearrangement, the vacancy's vanishing), or None.
force evaluations
    the sum over steps of ``Step.n_force_evals`` (energy + forces of the whole packing; a
    steepest-descent sweep over particles counts as one).
"""
from __future__ import annotations

import statistics
import time

import numpy as np

from sim.protocol import blas_threads, energy_drops, run
from sim.scene import named_scene

from ..machine import header
from ..records import SweepResult


def eps_vanish(steps) -> float | None:
    """Strain of the first step whose energy is below the previous step's (see module docstring).

    steps: sequence of records with ``.strain`` and ``.energy`` (sim.sweep_state.Step), in order.

    >>> from types import SimpleNamespace as S
    >>> eps_vanish([S(strain=0.01, energy=1.0), S(strain=0.02, energy=2.0), S(strain=0.03, energy=1.5)])
    0.03
    >>> eps_vanish([S(strain=0.01, energy=1.0)]) is None
    True
    """
    drops = energy_drops([s.strain for s in steps], [s.energy for s in steps])
    return drops[0][1] if drops else None


def sweep_scene(name="one-point", m=None, *, minimizer=None, tol_abs="default", tol_rel=None,
                verify=True, **overrides):
    """The scene a sweep benchmark times: ``named_scene(name, m=m, strain_max=0.10,
    stop="strain_max", ...)``: always the whole 0 to 10 % (the named cases otherwise stop 10 steps
    after the energy drop, which would make the work depend on where the drop falls).

    minimizer None keeps the Scene default ("newton"); tol_abs "default" keeps the Scene default
    (1e-9 E R) unless only ``tol_rel`` is given, which then is the only criterion (the paper's tau).
    """
    kw = dict(strain_max=0.10, stop="strain_max", verify=bool(verify))
    if minimizer is not None:
        kw["minimizer"] = minimizer
    if tol_abs == "default":
        if tol_rel is not None:
            kw["tol_abs"] = None
    else:
        kw["tol_abs"] = tol_abs
    if tol_rel is not None:
        kw["tol_rel"] = tol_rel
    kw.update(overrides)
    return named_scene(name, m=m, **kw)




def sweep_numbers(state) -> dict:
    """The counts of one sweep: steps, force evaluations, iterations, final energy, eps_vanish,
    convergence (reasons), whether every state was verified a minimum, saddle escapes, max force."""
    steps = state.steps
    return dict(
        steps=len(steps),
        force_evaluations=int(sum(s.n_force_evals for s in steps)),
        iterations=int(sum(s.n_iter for s in steps)),
        final_energy=float(steps[-1].energy) if steps else None,
        eps_vanish=eps_vanish(steps),
        all_converged=bool(all(s.converged for s in steps)),
        n_unconverged=int(sum(not s.converged for s in steps)),
        reasons=sorted({s.reason for s in steps}),
        all_minima=(None if any(s.is_minimum is None for s in steps)
                    else bool(all(s.is_minimum for s in steps))),
        saddle_escapes=int(sum(s.saddle_escapes for s in steps)),
        max_fmax=float(max(s.fmax for s in steps)) if steps else None,
    )


#: the warm-up runs last at least this long: on this machine the first second of work after an
#: idle spell runs 1.5x slower (the m = 20 sweep: 0.14-0.20 s in a process's first runs, 0.12 s
#: after), so one warm-up run of a 0.1 s sweep was not enough
WARMUP_S = 2.0


def warm_up(scene, seconds=WARMUP_S) -> None:
    """Untimed sweeps of ``scene``, at least one and for at least ``seconds`` in all."""
    t_w = time.perf_counter()
    run(scene)
    while time.perf_counter() - t_w < seconds:
        run(scene)


def time_sweep(scene, repeat=3, warmup=True, progress=None, keep_state=False):
    """Time ``sim.protocol.run(scene)``: untimed warm-up runs (which compile or load the kernels)
    for at least WARMUP_S seconds, then ``repeat`` timed runs; ``repeat = 0``: the kernels warmed up on a tiny scene
    (:func:`warm_up_kernels`) and one timed run, no repeats (for sweeps of minutes). Returns
    wall_s_median, wall_s_min, wall_s_all, the counts of the last run (steps, force_evaluations,
    final_energy, eps_vanish, ...), whether the repeats were bit-identical (energies and final
    positions), the scene and the tolerances used; with ``keep_state`` also the last run's
    SweepState, as (dict, state)."""
    repeat = int(repeat)
    if repeat < 0:
        raise ValueError(f"repeat must be an integer >= 0, got {repeat!r}")
    say = progress or (lambda msg: None)
    if repeat == 0:
        warm_up_kernels(say)
    elif warmup:
        say(f"warm-up runs of {scene.name} m={scene.m} ({scene.minimizer}), {WARMUP_S:g} s at least")
        warm_up(scene)
    walls, states = [], []
    for r in range(max(repeat, 1)):
        t0 = time.perf_counter()
        st = run(scene)
        walls.append(time.perf_counter() - t0)
        states.append(st)
        say(f"run {r + 1}/{repeat}: {walls[-1]:.3f} s")
    ref = states[0]
    identical = all(np.array_equal([s.energy for s in st.steps], [s.energy for s in ref.steps])
                    and np.array_equal(st.pos_n2, ref.pos_n2) for st in states[1:])
    out = dict(wall_s_median=float(statistics.median(walls)), wall_s_min=float(min(walls)),
               wall_s_all=[float(w) for w in walls], repeat=repeat, warmup=bool(warmup) and repeat > 0,
               bit_identical_repeats=bool(identical))
    out.update(sweep_numbers(states[-1]))
    out.update(minimizer=scene.minimizer, tolerances=dict(tol_abs=scene.tol_abs,
                                                           tol_rel=scene.tol_rel,
                                                           max_iter=scene.max_iter,
                                                           step_size=scene.step_size),
               verify=scene.verify, scene=scene.to_dict(), scene_key=scene.key(),
               n_particles=scene.n_particles)
    return (out, states[-1]) if keep_state else out


def sweep_benchmark(scene, *, repeat=3, blas=None, progress=None) -> SweepResult:
    """``vacfrac bench sweep``: :func:`time_sweep` of ``scene`` (the minimizer and its settings
    travel in it: :func:`sweep_scene` makes the benchmark's) with ``blas`` BLAS threads (None: as
    loaded), with the header, as a :class:`~validation.bench.records.SweepResult`."""
    with blas_threads(blas):
        head = header()
        out = time_sweep(scene, repeat=repeat, progress=progress)
    return SweepResult.from_json(head | dict(benchmark="sweep", blas_threads_requested=blas,
                                             blas_threads_applied=blas is not None) | out)


def warm_up_kernels(progress=None) -> float:
    """Compile (or load from the numba cache) every kernel the sweeps use: a tiny scene with each
    minimizer, and two pushes of m = 40 (the sparse path); returns the seconds it took."""
    t0 = time.perf_counter()
    for mz in ("newton", "fire", "sd"):
        run(named_scene("one-point", m=4, strain_step=1e-2, strain_max=0.02, minimizer=mz,
                        observables=("positions",), allow_unconverged=True))
    # the sparse path's kernels (CHOLMOD above the banded Cholesky's width, m > 37): a fresh
    # checkout compiles them in about 4 s, which would otherwise land in a timed large sweep
    run(named_scene("one-point", m=40, strain_step=1e-3, strain_max=0.002))
    if progress:
        progress(f"kernels ready ({time.perf_counter() - t0:.1f} s)")
    return time.perf_counter() - t0
