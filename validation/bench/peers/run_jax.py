"""JAX-MD running the suite's scene, for :mod:`validation.bench.peers.worker` (in the peers'
interpreter; ``jax`` and ``jax_md`` are imported only when a run starts).

``energy.soft_sphere_pair`` with sigma = 2R, epsilon = alpha c_pp (2R)^alpha (its law is
epsilon/alpha (1 - r/sigma)^alpha, so this is V_pp) plus
:func:`validation.bench.peers.law.walls_energy`, ``minimize.fire_descent`` run in a jitted
``lax.while_loop`` until max_i |f_i| <= ftol or a step cap.
"""
from __future__ import annotations

import time

import numpy as np

from .law import run_summary, soft_sphere_params, walls_energy

#: how to install JAX-MD for the peers
INSTALL = "make peers   (or: pip install -e '.[peers]')"

def jax_versions():
    from importlib.metadata import version
    import jax
    return dict(jax=jax.__version__, jaxlib=version("jaxlib"), jax_md=version("jax-md"),
                backend=jax.default_backend(), x64=bool(jax.config.jax_enable_x64))


def make_jax_relaxer(req, dt_start, dt_max, pairs="neighbor_list"):
    """The scene in JAX-MD, jitted. Returns ``(energy(pos, H, nbrs), relax, allocate)``:
    ``relax(pos0, nbrs, H) -> (pos, nbrs, n_steps, fmax, energy)`` runs ``minimize.fire_descent``
    inside ``lax.while_loop`` until max_i |f_i| <= ftol, max_steps, or a neighbor-list overflow
    (then the caller reallocates with ``allocate(pos)`` and relaxes again from the same start).
    ``pairs``: "neighbor_list" (``energy.soft_sphere_neighbor_list``, OrderedSparse, skin
    ``dr_threshold`` = the suite's skin, rebuilt by ``nbrs.update`` every step as JAX-MD does) or
    "dense" (``energy.soft_sphere_pair``, all N^2 pairs; ``nbrs`` is then None).

    One body on purpose (81 lines): ``total``, ``relax`` and the while loop's ``cond``/``body``
    close over the scene's constants and the pair function of ``pairs``, which ``jax.jit`` traces
    as constants; as module functions they would pass them as traced arguments, and the two pair
    variants differ only in the pair term and the neighbor list."""
    import jax
    import jax.numpy as jnp
    from jax_md import energy, minimize, partition, space
    sc = req["scene"]
    R, alpha, c_pp, c_pw, W, H0 = (float(sc[k]) for k in ("R", "alpha", "c_pp", "c_pw", "W", "H0"))
    ftol = float(req["settings"]["ftol"])
    max_steps = int(req["settings"]["jax"]["max_steps"])
    skin = float(req["settings"]["jax"]["skin"])
    js_nl = req["settings"]["jax"]["neighbor_list"]
    sigma, eps = soft_sphere_params(c_pp, R, alpha)
    f64 = jnp.float64
    # float64 arrays: jax_md's maybe_downcast turns Python floats into float32
    law = dict(sigma=jnp.array(sigma, f64), epsilon=jnp.array(eps, f64), alpha=jnp.array(alpha, f64))
    disp, shift = space.free()
    if pairs == "neighbor_list":
        # free space; the cell list needs a box holding every particle: a square of side
        # max(W, H0) + 2R (a Python float, hashable pytree metadata, see below)
        box = float(max(W, H0) + 2.0 * R)
        _, pair_nl = energy.soft_sphere_neighbor_list(
            disp, box, dr_threshold=skin, format=partition.OrderedSparse, **law)
        # the list itself from partition.neighbor_list with Python-float cutoffs: the one
        # soft_sphere_neighbor_list builds carries its cutoff as a jax array in the pytree
        # metadata, which jax 0.10 cannot compare when a second relaxer is traced
        neighbor_fn = partition.neighbor_list(disp, box, float(sigma), skin,
                                              format=partition.OrderedSparse,
                                              disable_cell_list=bool(js_nl["disable_cell_list"]),
                                              capacity_multiplier=float(js_nl["capacity_multiplier"]))

        def total(pos, H, nbrs):
            return pair_nl(pos, nbrs) + walls_energy(pos, W, H, c_pw, R, alpha, xp=jnp)

        def allocate(pos, extra_capacity=0):
            return neighbor_fn.allocate(jnp.asarray(pos), extra_capacity=int(extra_capacity))
    elif pairs == "dense":
        pair = energy.soft_sphere_pair(disp, **law)

        def total(pos, H, nbrs):
            return pair(pos) + walls_energy(pos, W, H, c_pw, R, alpha, xp=jnp)

        def allocate(pos, extra_capacity=0):
            return None
    else:
        raise ValueError(f"pairs must be neighbor_list or dense, got {pairs!r}")

    def fmax(F):
        return jnp.max(jnp.sqrt(jnp.sum(F * F, axis=1)))

    def overflow(nb):
        return jnp.array(False) if nb is None else nb.did_buffer_overflow != 0

    @jax.jit
    def relax(pos0, nbrs, H):
        e_fn = lambda pos, neighbor=None: total(pos, H, neighbor)  # noqa: E731
        init, apply = minimize.fire_descent(e_fn, shift, dt_start=dt_start, dt_max=dt_max)
        if nbrs is not None:
            nbrs = nbrs.update(pos0)
        state = init(pos0, neighbor=nbrs)

        def cond(c):
            s, nb, i = c
            return (fmax(s.force) > ftol) & (i < max_steps) & ~overflow(nb)

        def body(c):
            s, nb, i = c
            s = apply(s, neighbor=nb)
            if nb is not None:
                nb = nb.update(s.position)
            return s, nb, i + 1

        state, nbrs, n = jax.lax.while_loop(cond, body, (state, nbrs, 0))
        return state.position, nbrs, n, fmax(state.force), e_fn(state.position, nbrs)

    return jax.jit(total), relax, allocate


def missing() -> str | None:
    """Why JAX-MD cannot run in this interpreter (one line), or None when it can."""
    try:
        import jax
        jax.config.update("jax_enable_x64", True)
        import jax_md  # noqa: F401
        jax_versions()
    except Exception as exc:
        return f"{type(exc).__name__}: {exc}"
    return None


def run_jax(req, progress):
    """The worker's JAX-MD side of a request ``req`` (:func:`validation.bench.peers.benchmark
    .build_request`): for every variant of ``req["settings"]["jax"]`` one warm-up sweep that records
    each push, ``repeat`` timed sweeps and their summary; a variant that fails is one error row.
    ``progress(msg)`` reports each sweep. {"status": "missing", ...} when JAX-MD is not installed.

    One body on purpose (111 lines, its ``one`` variant 85): it runs in the peers' interpreter
    (jax imported here), and ``one``/``sweep`` close over the jitted relaxer, the start, the
    heights and the budget of the request; split into module functions, those would travel as
    eight or more loose arguments. It runs under ``vacfrac bench peers`` (the peers' venv), not
    under ``make test``."""
    why = missing()
    if why is not None:
        return dict(status="missing", error=why, install=INSTALL)
    import jax
    import jax.numpy as jnp
    info = jax_versions()
    sc = req["scene"]
    heights = [float(h) for h in sc["heights"]]
    n_push = len(heights) - 1
    repeat = int(req["settings"]["repeat"])
    ftol = float(req["settings"]["ftol"])
    js = req["settings"]["jax"]
    out = dict(status="ok", version=info, runs=[])
    pos0 = np.asarray(req["pos0"], dtype=np.float64)

    def one(variant):
        dt_start, dt_max = float(variant["dt_start"]), float(variant["dt_max"])
        pairs = variant.get("pairs", "neighbor_list")
        t0 = time.perf_counter()
        total, relax, allocate = make_jax_relaxer(req, dt_start, dt_max, pairs)
        jax.block_until_ready(relax(jnp.asarray(pos0), allocate(pos0), heights[1]))
        compile_s = time.perf_counter() - t0
        if req.get("check_states"):
            grad = jax.jit(jax.grad(total))
            out.setdefault("check_states", {})[f"soft_sphere {pairs}"] = [
                dict(step=c["step"], energy=float(total(jnp.asarray(c["pos"]), c["H"], allocate(c["pos"]))),
                     f_n2=(-np.asarray(grad(jnp.asarray(c["pos"]), c["H"], allocate(c["pos"])))).tolist())
                for c in req["check_states"]]

        budget = js.get("budget_s")

        def sweep(record):
            pos = pos0.copy()
            nbrs = allocate(pos)
            steps = []
            reallocs = 0
            t_start = time.perf_counter()
            for k in range(1, n_push + 1):
                if record and budget is not None and time.perf_counter() - t_start > budget:
                    progress(f"jax-md dt_start={dt_start:g}: over the budget of {budget:g} s "
                             f"at push {k - 1}/{n_push}")
                    break
                pos[:, 1] *= heights[k] / heights[k - 1]
                for attempt in range(1, 11):
                    p, nb, n, fm, e = relax(jnp.asarray(pos), nbrs, heights[k])
                    if nb is None or not bool(nb.did_buffer_overflow):
                        break
                    # overflow: a list with 10 % more room per attempt, the same start again
                    nbrs = allocate(pos, extra_capacity=0.1 * attempt * nb.idx.shape[-1])
                    reallocs += 1
                else:
                    raise RuntimeError(f"step {k}: the neighbor list overflowed 10 times")
                nbrs = nb
                pos = np.array(p)  # blocks until ready
                finite = bool(np.isfinite(float(e)) and np.all(np.isfinite(pos)))
                if record:
                    fm = float(fm)
                    steps.append(dict(step=k, energy=float(e), fmax=fm, n_iter=int(n),
                                      n_force_evals=int(n) + 1, converged=bool(fm <= ftol),
                                      reason=("fmax <= ftol" if fm <= ftol else
                                              "max_steps" if finite else "non_finite"),
                                      pos=pos.tolist()))
                else:
                    steps.append(float(e))
                if not finite:  # diverged: the rest of the sweep would be NaN
                    break
            return steps, reallocs

        label = f"jax-md {pairs} dt_start={dt_start:.4g} dt_max={dt_max:.4g}"
        t0 = time.perf_counter()
        steps, reallocs = sweep(True)
        warm_s = time.perf_counter() - t0
        over = len(steps) < n_push and all(np.isfinite(s["energy"]) for s in steps)
        walls = [warm_s] if over or repeat == 0 else []  # repeat 0: the first sweep is the timing
        identical = not over
        for r in range(0 if over else int(variant.get("repeat", repeat))):
            t0 = time.perf_counter()
            es, _ = sweep(False)
            walls.append(time.perf_counter() - t0)
            identical &= es == [s["energy"] for s in steps]
            progress(f"{label}: run {r + 1} {walls[-1]:.3f} s")
        pair_desc = ("energy.soft_sphere_neighbor_list (OrderedSparse, dr_threshold "
                     f"{js['skin']:g}, updated every step)" if pairs == "neighbor_list"
                     else "energy.soft_sphere_pair (all pairs)")
        res = dict(
            peer="jax-md", label=label, status="ok", min_style="fire_descent", pairs=pairs,
            settings=dict(pair=f"{pair_desc}, space.free(), sigma = 2R, epsilon = alpha c_pp (2R)^alpha, "
                               "alpha, float64",
                          wall="custom jitted sum of c_pw max(R - h, 0)^alpha over the four walls",
                          minimizer=f"minimize.fire_descent(dt_start={dt_start:.6g}, dt_max={dt_max:.6g}, "
                                    "other parameters JAX-MD defaults) in a jitted lax.while_loop until "
                                    f"max_i |f_i| <= {ftol:g} or {js['max_steps']} steps",
                          note=variant.get("note", "")),
            compile_s=float(compile_s), warm_up_s=float(warm_s), bit_identical_repeats=bool(identical),
            dt_start=dt_start, dt_max=dt_max, over_budget=bool(over), pushes_done=len(steps),
            neighbor_reallocations=int(reallocs),
            **run_summary(steps, walls))
        progress(f"{label}: median {res['wall_s_median']:.3f} s, "
                 f"{res['force_evaluations']} force evaluations")
        return res

    for variant in js["variants"]:
        try:
            out["runs"].append(one(variant))
        except Exception as exc:
            label = f"jax-md {variant.get('pairs', 'neighbor_list')} dt_start={variant['dt_start']:.4g}"
            out["runs"].append(dict(peer="jax-md", label=label, min_style="fire_descent",
                                    status="error", error=f"{type(exc).__name__}: {exc}"))
            progress(f"{label}: error {exc}")
    return out
