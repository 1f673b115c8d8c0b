"""A scene from a mapping of its field names (plus an optional ``base``: a built-in case), or from
a TOML file of them (:func:`load_scene_toml`); the TOML reader the sweep files share
(:func:`read_toml`: a regular file under a cap, UTF-8, TOML, each refusal one line)."""
from __future__ import annotations

import dataclasses
import tomllib

from .scene import Scene, named_scene
from .store.files import FileRefused, read_regular


def scene_from_dict(d: dict) -> Scene:
    """Build a scene from a mapping of field names (plus optional ``base``: a built-in case)."""
    d = dict(d)
    fields = {f.name for f in dataclasses.fields(Scene)}
    unknown = sorted(set(d) - fields - {"base"})
    if unknown:
        raise ValueError(f"unknown scene key(s) {unknown}; valid keys: ['base'] + {sorted(fields)}")
    if "vacancies" in d:
        try:
            d["vacancies"] = tuple(tuple(v) if not isinstance(v, (int, float)) else v
                                   for v in d["vacancies"])
        except TypeError:
            raise ValueError(f"vacancies must be a list of [row, index] pairs, got "
                             f"{d['vacancies']!r}") from None
    if "observables" in d and not isinstance(d["observables"], str):  # a string is one name
        try:
            d["observables"] = tuple(d["observables"])
        except TypeError:
            pass  # not a list: Scene says what it must be
    base = d.pop("base", None)
    if base is not None:
        return named_scene(base, **d)
    return Scene(**d)


#: A scene file is a few hundred bytes of TOML; anything far larger is not one.
MAX_SCENE_BYTES = 1 << 20


def read_toml(path, what="scene file", hint="give a TOML file or --scene NAME",
              max_bytes=MAX_SCENE_BYTES) -> dict:
    """The parsed TOML file at ``path`` (a scene file, a sweep file), read by
    :func:`sim.store.files.read_regular` (a regular file of at most ``max_bytes``, never a FIFO or a
    device). Refused with one line (ValueError) naming ``what`` and the path, ending with ``hint``
    where the path is wrong: missing, not a regular file, over the cap, unreadable, not UTF-8
    text, not TOML or nested too deeply for the parser."""
    if "\x00" in str(path):
        raise ValueError(f"{what} {str(path)!r}: a path cannot hold a NUL byte")
    try:
        raw = read_regular(path, max_bytes, what)
    except FileRefused as exc:
        where = f"; {hint}" if exc.kind in ("missing", "not regular") else ""
        raise ValueError(f"{exc}{where}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ValueError(f"{what} {path} is not UTF-8 text, so not TOML (byte {exc.start})") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{what} {path}: not valid TOML: {exc}") from None
    except RecursionError:
        raise ValueError(f"{what} {path}: not valid TOML (nested too deeply)") from None


def load_scene_toml(path) -> Scene:
    """Load a scene from a TOML file whose top-level keys are Scene fields (and ``base``), or a
    single ``[scene]`` table of them. Refused with one line (ValueError) naming the file: a path
    that is missing, a folder, not a regular file or unreadable, a file that is empty, over 1 MB,
    not UTF-8 text or not TOML (:func:`read_toml`), and any bad field."""
    data = read_toml(path)
    if "scene" in data and isinstance(data["scene"], dict) and len(data) == 1:
        data = data["scene"]
    if not data:
        raise ValueError(f"scene file {path} is empty: give at least one field (e.g. base = "
                         f"\"one-point\"); valid keys: ['base'] + {sorted(f.name for f in dataclasses.fields(Scene))}")
    try:
        return scene_from_dict(data)
    except ValueError as exc:
        raise ValueError(f"scene file {path}: {exc}") from None
