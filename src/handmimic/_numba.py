"""numba when it is there: the one place :mod:`handmimic.vision.fastmatch` and
:mod:`handmimic.hand.fastik` get their compiler and their on/off switch from.

numba is a declared dependency; without it (``HAVE_NUMBA`` False) :func:`jit` returns the
plain Python function and every :class:`Switch` reads off, so the callers keep their
cv2 / NumPy code.
"""

from __future__ import annotations

try:  # pragma: no cover - the import itself
    import numba as _nb
    HAVE_NUMBA = True
except Exception:  # pragma: no cover - keep working without it
    _nb = None
    HAVE_NUMBA = False

__all__ = ["HAVE_NUMBA", "Switch", "jit"]


def jit(f, **flags):
    """``numba.njit(cache=True, nogil=True, **flags)(f)`` (compiled once per machine into
    ``__pycache__``), or ``f`` itself without numba."""
    return _nb.njit(cache=True, nogil=True, **flags)(f) if HAVE_NUMBA else f


class Switch:
    """A module's compiled kernels on or off (tests and benchmarks compare the two paths)."""

    def __init__(self) -> None:
        self._on = True

    def enabled(self) -> bool:
        """Are the compiled kernels used (numba present, and not switched off by :meth:`use`)?"""
        return HAVE_NUMBA and self._on

    def use(self, on: bool) -> None:
        """Switch the compiled kernels on or off."""
        self._on = bool(on)
