"""`handmimic calibrate hand`: not built yet."""

import click

from handmimic.errors import NotAvailableYet


@click.command("hand", context_settings={"ignore_unknown_options": True, "allow_extra_args": True})
def hand():
    """Not available yet."""
    raise NotAvailableYet("`handmimic calibrate hand` is not available yet")
