"""The story of a scene as the figures draw it (the paper's Figs. 2, 4, 5): at each story step the
particles, their energies and the Delaunay defects read off them, with the glide paths.

:func:`scene_story` turns an analysis result into a frozen :class:`Story`; the figure functions only
draw it.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim.lattice import lattice_positions, site_position

from ..analysis.defects import find_defects
from ..analysis.scene import STORY_LABELS
from ..analysis.glide import GlideTrack, tracks_before_vanishing
from ..record import Record


@dataclass(frozen=True, eq=False)
class Panel(Record):
    """One story step: ``pos`` (N, 2) and per-particle energy ``e_n`` (E R^2), the box height H,
    the triangulation's edges ``edges`` (E, 2) (particle indices), the interior disclinations
    ``disclination_i`` with charges ``disclination_q`` (+1 five-fold, -1 seven-fold), and the
    four-fold wall vertices ``fourfold_i``."""

    ARRAYS = ("pos", "e_n", "edges", "disclination_i", "disclination_q", "fourfold_i")

    label: str
    step: int
    strain: float
    H: float
    pos: np.ndarray
    e_n: np.ndarray
    edges: np.ndarray
    disclination_i: np.ndarray
    disclination_q: np.ndarray
    fourfold_i: np.ndarray


@dataclass(frozen=True, eq=False)
class Story(Record):
    """A scene's facts (name, m, n, alpha, R, box width W) and its story panels in order of step
    (one per distinct step), with the glide tracks up to the vanishing."""

    NESTED = {"panels": ("tuple", Panel), "tracks": ("tuple", GlideTrack)}
    TUPLES = ("entries",)

    name: str
    m: int
    n: int
    alpha: float
    R: float
    W: float
    panels: tuple[Panel, ...]
    tracks: tuple[GlideTrack, ...]
    entries: tuple[tuple[str, int, float], ...] = ()   # every story label with its step and strain

    @property
    def merged(self) -> tuple[str, ...]:
        """Labels whose step an earlier label already names (drawn once)."""
        return tuple(lab for k, (lab, step, _) in enumerate(self.entries)
                     if any(step == s for _, s, _ in self.entries[:k]))


@dataclass(frozen=True)
class Belt(Record):
    """The square-lattice belt of a sweep: most particles with a square cell at any step, at the
    last step (exact counts), the largest count after the vanishing (None if it is not seen), and
    the last step's strain."""

    DERIVED = ("heals",)

    max_square: int
    last_square: int
    max_after_vanishing: int | None
    last_strain: float

    @property
    def heals(self) -> bool:
        """The belt appears after the vanishing and is smaller at the last step."""
        return bool(self.max_after_vanishing) and self.last_square < self.max_after_vanishing


def belt(result) -> Belt:
    """The :class:`Belt` of an analysis result (``n_square`` of each step)."""
    steps = result.steps
    sq = [s.get("n_square", 0) for s in steps]
    va = result.eps_vanish
    after = [s.get("n_square", 0) for s in steps if va and s["strain"] > va.bracket[1]]
    return Belt(max(sq) if sq else 0, sq[-1] if sq else 0, max(after) if after else None,
                steps[-1]["strain"] if steps else 0.0)


@dataclass(frozen=True, eq=False)
class Layout(Record):
    """The built scene before any push (the paper's Fig. 1): its name, size, particle radius R, box
    width W and stress-free height H0, the particle centres ``pos`` (N, 2), the vacancy sites
    ``vacancies`` ((k, j), ...) and their centres ``vacancy_pos`` (V, 2)."""

    ARRAYS = ("pos", "vacancy_pos")
    TUPLES = ("vacancies",)

    name: str
    m: int
    n: int
    R: float
    W: float
    H0: float
    pos: np.ndarray
    vacancies: tuple
    vacancy_pos: np.ndarray

    @property
    def n_particles(self) -> int:
        return len(self.pos)


def scene_layout(scene) -> Layout:
    """The :class:`Layout` of a :class:`sim.scene.Scene`."""
    pos, _ = lattice_positions(scene.m, scene.n, scene.vacancies, scene.R, scene.first_row_long)
    vac = [site_position(k, j, scene.m, scene.R, scene.first_row_long) for k, j in scene.vacancies]
    return Layout(scene.name, scene.m, scene.n, scene.R, scene.W, scene.H0, np.asarray(pos),
                  tuple(scene.vacancies), np.asarray(vac).reshape(-1, 2))


def _panel(label, st, W, R) -> Panel:
    pos = np.asarray(st.pos, float)
    d = find_defects(pos, W, st.H, R)
    return Panel(label=label, step=st.step, strain=st.strain, H=st.H, pos=pos,
                 e_n=np.asarray(st.e_n, float), edges=np.asarray(d.triangulation.edge_e2),
                 disclination_i=np.asarray(d.disclination_i), disclination_q=np.asarray(d.disclination_q),
                 fourfold_i=np.asarray(d.fourfold_boundary_i))


def scene_story(result) -> Story:
    """The :class:`Story` of an analysis result: its story steps in the order of STORY_LABELS,
    and its panels, each distinct step once (the first label that names it), in order of step."""
    sc = result.scene
    W = 2.0 * sc["R"] * sc["m"]
    order = {lab: k for k, lab in enumerate(STORY_LABELS)}
    story = sorted(result.story.items(),          # the same whatever the dict order
                   key=lambda t: (order.get(t[0], len(order)), t[0]))
    seen, items = set(), []
    for label, st in story:
        if st.step not in seen:
            seen.add(st.step)
            items.append((label, st))
    items.sort(key=lambda t: t[1].step)
    return Story(name=sc["name"], m=sc["m"], n=sc["n"], alpha=sc["alpha"], R=sc["R"], W=W,
                 panels=tuple(_panel(lab, st, W, sc["R"]) for lab, st in items),
                 tracks=tracks_before_vanishing(result),
                 entries=tuple((lab, st.step, st.strain) for lab, st in story))
