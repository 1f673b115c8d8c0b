"""The benchmarks' results as frozen records: what ``vacfrac bench`` writes to ``BENCH_DIR/*.json``
and what the report reads back.

Each record's fields are the keys of its JSON object, in the units the benchmark measured
(seconds of wall time, strains as fractions, energies E R^2, forces E R). ``to_json`` gives the
object the benchmark writes (``report.cli.bench`` sorts the keys); ``from_json`` reads a written
file back and refuses one with missing or unknown keys (validation.record).
Inner rows (per setting, per size, per peer run) stay the JSON objects the benchmark made; each
field's docstring line says what they hold.
"""
from __future__ import annotations

from dataclasses import dataclass

from ..record import Record


@dataclass(frozen=True)
class BenchHeader(Record):
    """Where and when a benchmark ran (validation.bench.machine.header): ISO ``date``, ``machine``
    (platform, cpu, cpu_count, load_average, thread_env), library ``versions`` and the loaded
    ``blas`` libraries (threadpoolctl's list, or a note why there is none)."""

    date: str
    machine: dict
    versions: dict
    blas: list | str


@dataclass(frozen=True)
class SweepResult(BenchHeader):
    """One timed sweep (``vacfrac bench sweep``, validation.bench.suite.sweep): the BLAS threads asked
    for (None: as loaded); the median, minimum and every timed run's wall time of ``repeat`` runs
    after a warm-up; whether the repeats were bit-identical; the counts of the last run (steps,
    force evaluations, iterations, final energy, eps_vanish, convergence and its ``reasons``,
    all_minima (None when unverified), saddle escapes, largest max force); the minimizer, its
    ``tolerances`` (tol_abs, tol_rel, max_iter, step_size), verify, the scene and its key."""

    benchmark: str
    blas_threads_requested: int | None
    blas_threads_applied: bool
    wall_s_median: float
    wall_s_min: float
    wall_s_all: list
    repeat: int
    warmup: bool
    bit_identical_repeats: bool
    steps: int
    force_evaluations: int
    iterations: int
    final_energy: float | None
    eps_vanish: float | None
    all_converged: bool
    n_unconverged: int
    reasons: list
    all_minima: bool | None
    saddle_escapes: int
    max_fmax: float | None
    minimizer: str
    tolerances: dict
    verify: bool
    scene: dict
    scene_key: str
    n_particles: int


@dataclass(frozen=True)
class SweepSet(Record):
    """``sweep.json``: configuration label (e.g. ``verify_blas_1``) -> :class:`SweepResult`. Its JSON
    is that mapping itself (the labels are the keys), each run key-checked."""

    NESTED = {"runs": ("dict", SweepResult)}

    runs: dict

    def to_json(self) -> dict:
        return super().to_json()["runs"]

    @classmethod
    def from_json(cls, d: dict) -> SweepSet:
        return None if d is None else super().from_json({"runs": d})


@dataclass(frozen=True)
class AccuracyResult(BenchHeader):
    """``accuracy.json`` (validation.bench.suite.accuracy): run time against error on the main scene.
    ``entries``: one object per minimizer setting (label, minimizer, tolerances, wall_s_median,
    force_evaluations, the errors against the reference, pareto flags, ...); ``reference``: the
    reference run's label, time and counts; ``pareto_front`` / ``pareto_front_evals``: the front
    against run time and against force evaluations; ``pareto_axes``: (time key, error key)."""

    benchmark: str
    scene: dict
    n_particles: int
    verify: str
    allow_unconverged: bool
    repeat: int
    budget_s_per_setting: float
    warm_up_s: float
    reference: dict
    entries: list
    pareto_front: list
    pareto_axes: list
    pareto_front_evals: list
    total_s: float
    blas_threads_requested: int | None
    blas_threads_applied: bool


@dataclass(frozen=True)
class ScalingResult(BenchHeader):
    """``scaling.json`` (validation.bench.suite.scaling): cost against N. ``rows``: one object per size
    (m, n, N, kernel timings, ``relax``: minimizer -> relaxation record, peak_rss_mb); ``fits``:
    quantity -> log-log exponent and prefactor; ``relax_max_n``: the largest N each minimizer
    relaxed; ``big_relaxation``: the N = 1e5 relaxation (with ``newton_one_factorization``);
    ``big_push``: the protocol's own push at that N (quasi_static_push_record), None when not
    run."""

    SPARSE = ("big_push",)

    benchmark: str
    strain: float
    tol_abs: float | None
    relax_max_n: dict
    rows: list
    fits: dict
    big_relaxation: dict
    total_s: float
    memory_note: str
    blas_threads_requested: int | None
    blas_threads_applied: bool
    big_push: dict | None = None


@dataclass(frozen=True)
class PeersResult(BenchHeader):
    """``peers.json`` and ``peers-mM-Epct.json`` (validation.bench.peers.benchmark): the suite's sweep
    (``suite``: time_sweep's object with the energies and strains of its pushes) and every peer
    setting's on the same scene. ``peers``: peer -> status, version, settings, tabulation error and
    its ``runs``; ``rows``: one object per peer run (status, times, ratio to the suite,
    agreement); ``fastest_peer``: the fastest setting whose every push converged (label,
    wall_s_median, ratio_to_suite) or None; ``definitions``: the text defining the columns."""

    benchmark: str
    scene: dict
    scene_key: str
    n_particles: int
    m: int
    strain_max: float
    budget_s: float | None
    agree_rel: float
    check_steps: list
    peers_python: str
    suite: dict
    peers: dict
    rows: list
    fastest_peer: dict | None
    definitions: str


@dataclass(frozen=True)
class PeersSizes(Record):
    """``peers-sizes.json`` (validation.bench.peers.sizes.size_summary): per size a row (m, N, pushes,
    suite_s, the fastest converging peer and its peer_s, their ratio against ``target_ratio``,
    met, the load average), ``fits``: the exponent of the cost per push against N (suite, peer);
    ``suite_only``: the suite's sweeps at sizes no peer ran, when given."""

    SPARSE = ("suite_only",)

    benchmark: str
    target_ratio: float
    rows: list
    fits: dict
    suite_only: dict | None = None


@dataclass(frozen=True)
class FoldResult(BenchHeader):
    """``vacfrac bench fold`` (validation.bench.fold): the vanishing fold by continuation against
    the bisection, both from the last state before it (``start_strain``; the sweep saw the
    vanishing at ``next_strain``). ``bisection``: bracket, value, error, trials, wall_s_median,
    wall_s_all, resolution; ``continuation``: value, error, residual, converged, points,
    newton_iterations, wall_s_median, wall_s_all, tolerance; ``speedup`` = bisection time /
    continuation time, ``finer_by`` = bisection error / continuation error."""

    benchmark: str
    scene: dict
    n_particles: int
    sweep_s: float
    start_strain: float
    next_strain: float
    bisection: dict
    continuation: dict
    fold_in_bracket: bool
    speedup: float
    finer_by: float
    meets_target: bool
    repeat: int


@dataclass(frozen=True)
class CostsResult(BenchHeader):
    """``vacfrac bench costs`` (validation.bench.peers.costs): ``events``, the event names in order;
    per size a row (m, N, strain_max, pushes, wall_s, force_evaluations, iterations, all_minima,
    final_energy; ``events``: per event count, seconds, seconds_per_call; ``per_push``: strain,
    wall_s, n_iter, force_evaluations, per event the count and ``seconds``; ``peer``: the fastest
    converging peer of that sweep's peers file (label, wall_s, force_evaluations,
    seconds_per_force_eval, suite_wall_s, file) or None); ``definitions``."""

    benchmark: str
    events: list
    rows: list
    definitions: str


@dataclass(frozen=True)
class SlideResult(BenchHeader):
    """``vacfrac bench slide`` (validation.bench.peers.slide): the sweeps with Newton alone and with
    ``Scene.fire_through`` = ``tau``; per size a row (m, N, strain_max, pushes, tau, repeat; both
    kinds' wall times, medians and per-push times; speedup; strains, rel_diff per push,
    max_rel_diff, pushes_apart (above ``agree_rel``), slide_lower; all_minima of each; force
    evaluations of each; ``peer`` (as CostsResult's) or None, and with it ratio_default,
    ratio_slide, ratio_slide_in_peers_run); ``definitions``."""

    benchmark: str
    tau: float
    agree_rel: float
    rows: list
    definitions: str


@dataclass(frozen=True)
class CheckpointResult(BenchHeader):
    """What ``vacfrac bench checkpoint`` writes (checkpoint.json): one row of validation.bench.suite.checkpoint.time_saves
    per number of pushes (keys as in the module docstring, plus m, n_particles, pushes, saves and
    save_s_total)."""

    benchmark: str
    rows: list


@dataclass(frozen=True)
class OtherBench:
    """A benchmark file that is none of the records above, or could not be read (``data`` =
    {"error": text}): the report lists its scalar fields."""

    data: object

    def to_json(self):
        return self.data


#: the record of each ``benchmark`` key
_BY_BENCHMARK = {"accuracy": AccuracyResult, "scaling": ScalingResult, "peers": PeersResult,
                 "peers_sizes": PeersSizes, "fold": FoldResult, "costs": CostsResult,
                 "slide": SlideResult, "checkpoint": CheckpointResult}


def read_bench(data) -> object:
    """The record of a parsed benchmark file: by its ``benchmark`` key, :class:`SweepSet` for an
    object of sweeps, else (or when it does not fit its record) :class:`OtherBench`."""
    if not isinstance(data, dict):  # parsed JSON, not an object: no record
        return OtherBench(data)
    kind = _BY_BENCHMARK.get(data.get("benchmark"))
    try:
        if kind is not None:
            return kind.from_json(data)
        if data and all(isinstance(v, dict) and v.get("benchmark") == "sweep" for v in data.values()):
            return SweepSet.from_json(data)
    except (TypeError, ValueError):
        pass
    return OtherBench(data)
