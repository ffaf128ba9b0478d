"""The one exception type a user mistake turns into.

Library code raises :class:`HandmimicError` (or a subclass) with a sentence a user
understands: what was wrong, in which file or key, and what to do. The command
line prints it as one line on stderr and exits non-zero; it never shows a
traceback for bad input.
"""


class HandmimicError(Exception):
    """Bad input or a failed precondition, explained in one sentence."""


class NotAvailableYet(HandmimicError):
    """A sub-command whose stage is not built yet (exit status 2)."""
