"""`handmimic bench movements|speed`."""

import click

from handmimic.errors import NotAvailableYet


@click.group("bench")
def command():
    """The paper's 17-movement table and the speed figures."""


@command.command("movements", context_settings={"ignore_unknown_options": True, "allow_extra_args": True})
def movements():
    """The paper's table, measured (not available yet)."""
    raise NotAvailableYet("`handmimic bench movements` is not available yet")


@command.command("speed", context_settings={"ignore_unknown_options": True, "allow_extra_args": True})
def speed():
    """Per-stage and whole-pipeline speed (not available yet)."""
    raise NotAvailableYet("`handmimic bench speed` is not available yet")
