"""The switch table behind every ``vision/speedNN.py`` module (sessions 14-22): each module names its
equal-output speed-ups in ``SWITCHES`` (name -> the one-element list its code reads) and takes its
``DEFAULTS``, ``use`` and ``restore`` from :func:`switches`."""

from __future__ import annotations


def switches(table: dict[str, list]):
    """``(DEFAULTS, use, restore)`` for one module's switch ``table``: the states as shipped; ``use(on,
    names=None)`` switches the named speed-ups (default: all) on or off; ``restore()`` puts every switch
    back to its shipped state."""
    defaults = {n: v[0] for n, v in table.items()}

    def use(on: bool, names=None) -> None:
        """Switch the named speed-ups (default: all) on or off."""
        for n in (table if names is None else names):
            table[n][0] = bool(on)

    def restore() -> None:
        """Every switch back to its shipped state (``DEFAULTS``)."""
        for n, v in defaults.items():
            table[n][0] = v

    return defaults, use, restore
