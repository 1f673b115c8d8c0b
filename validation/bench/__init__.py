"""Benchmarks of the relaxer and its peers (``vacfrac bench``), apart from the validation proper.

machine      the date, machine, versions and BLAS threads every result carries
sweep        wall time of one scene's whole quasi-static sweep
accuracy     run time against error on the paper's main scene, per minimizer setting
scaling      cost against the number of particles, up to N = 1e6
peers        LAMMPS and JAX-MD on the same scene beside the suite: time and agreement
fold         the vanishing strain by continuation against the bisection, timed
checkpoint   what a checkpoint save costs (time, bytes) at the first and the last of 10000 pushes
verdicts     what the benchmark files decide (the default minimizer, the sweep's target)
peer_worker  the peers' side, run in the peers' interpreter (with peer_law, peer_lammps,
             peer_jax); imports nothing of the suite

Everything here measures and returns JSON-friendly dicts (numbers, strings, lists, None); the
command line writes them to ``report.paths.BENCH_DIR`` (report/out/bench/), where the report
reads them. Only public functions of ``sim`` are used. This file imports nothing, so that the
peers' interpreter can run ``python -m validation.bench.peers.worker`` without the suite's
dependencies.
"""
