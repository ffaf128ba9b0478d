"""`handmimic calibrate stereo|hand`."""

import click

from handmimic.errors import NotAvailableYet


@click.group("calibrate")
def command():
    """Calibrate the stereo rig (chessboard pairs) or the user's hand model."""


@command.command("stereo", context_settings={"ignore_unknown_options": True, "allow_extra_args": True})
def stereo():
    """Stereo calibration from chessboard pairs (not available yet)."""
    raise NotAvailableYet("`handmimic calibrate stereo` is not available yet")


@command.command("hand", context_settings={"ignore_unknown_options": True, "allow_extra_args": True})
def hand():
    """The user's hand model from an initial-pose sequence (not available yet)."""
    raise NotAvailableYet("`handmimic calibrate hand` is not available yet")
