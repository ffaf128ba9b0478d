"""`handmimic calibrate stereo`: not built yet."""

import click

from handmimic.errors import NotAvailableYet


@click.command("stereo", context_settings={"ignore_unknown_options": True, "allow_extra_args": True})
def stereo():
    """Not available yet."""
    raise NotAvailableYet("`handmimic calibrate stereo` is not available yet")
