"""`handmimic calibrate stereo|hand`: the group; each sub-command has its own module."""

import click

from handmimic.commands.calibrate_hand import hand
from handmimic.commands.calibrate_stereo import stereo


@click.group("calibrate")
def command():
    """Calibrate the stereo rig (chessboard pairs) or the user's hand model."""


command.add_command(stereo)
command.add_command(hand)
