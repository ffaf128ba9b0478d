"""`handmimic sim`: not built yet (see the issues)."""

import click

from handmimic.errors import NotAvailableYet


@click.command("sim", context_settings={"ignore_unknown_options": True, "allow_extra_args": True})
def command():
    """Not available yet."""
    raise NotAvailableYet("`handmimic sim` is not available yet")
