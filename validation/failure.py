"""A computation that failed, as a result: :class:`AnalysisError` (what the executor's error
policy and the failure memo of a scene's analysis give), and :func:`ok`."""
from __future__ import annotations

from dataclasses import dataclass

from .record import Record


@dataclass(frozen=True)
class AnalysisError(Record):
    """A computation that failed: ``error`` (one line: the exception's type and text) and, when
    known, the scene it was for (``Scene.to_dict()``) and its key."""

    SPARSE = ("scene", "scene_key")

    error: str
    scene: dict | None = None
    scene_key: str | None = None

    @classmethod
    def of(cls, exc: BaseException, scene=None) -> AnalysisError:
        """The record of ``exc`` (its type and message), for ``scene`` when given."""
        return cls(f"{type(exc).__name__}: {exc}", None if scene is None else scene.to_dict(),
                   None if scene is None else scene.key())


def ok(result) -> bool:
    """A result that was computed and did not fail (not None, not an :class:`AnalysisError`)."""
    return result is not None and not isinstance(result, AnalysisError)
