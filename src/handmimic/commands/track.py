"""`handmimic track`: not built yet (see the issues)."""

import click

from handmimic.errors import NotAvailableYet


@click.command("track", context_settings={"ignore_unknown_options": True, "allow_extra_args": True})
def command():
    """Not available yet."""
    raise NotAvailableYet("`handmimic track` is not available yet")
