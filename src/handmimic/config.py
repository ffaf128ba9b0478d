"""Stage settings from mappings (the sections of a YAML file).

:func:`read_yaml` reads any of the project's YAML files (settings, hand
files, robot descriptions) with one clear error for a missing, unreadable or
malformed file.

Every stage's settings are a dataclass whose ``__post_init__`` validates its
values; :func:`dataclass_from_dict` builds one from a mapping, turning unknown
keys and wrongly typed values into one :class:`HandmimicError` that names the
stage, so a bad file is refused at load time, not deep inside a frame loop.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any, TypeVar

from handmimic.errors import HandmimicError

T = TypeVar("T")


def dataclass_from_dict(cls: type[T], d: dict[str, Any] | None, what: str) -> T:
    """``cls(**d)`` with one clear error for an unknown key or a bad value (``what``: the stage's name)."""
    d = dict(d or {})
    names = {f.name for f in dataclasses.fields(cls)}
    bad = sorted(set(d) - names)
    if bad:
        raise HandmimicError(f"{what} config: unknown key(s) {bad}; known keys are {sorted(names)}")
    try:
        return cls(**d)
    except TypeError as e:  # wrong value types
        raise HandmimicError(f"{what} config: {e}") from None


def read_yaml(path: str | Path, what: str) -> Any:
    """The parsed content of a YAML file; one clear error naming ``what`` (e.g. "hand file") otherwise."""
    import yaml

    p = Path(path)
    if not p.is_file():
        raise HandmimicError(f"{what} {p} does not exist")
    try:
        return yaml.safe_load(p.read_text())
    except OSError as e:
        raise HandmimicError(f"cannot read {what} {p}: {e.strerror}") from None
    except yaml.YAMLError as e:
        raise HandmimicError(f"{what} {p} is not valid YAML: {str(e).splitlines()[0]}") from None
