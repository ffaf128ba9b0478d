"""The `handmimic` command line (DESIGN.md contract 4).

One entry point; each sub-command lives in its own module under
``handmimic.commands`` and is a thin shell over library functions that the tests
call directly. User mistakes become one line on stderr and a non-zero exit:

* :class:`~handmimic.errors.HandmimicError` -> ``handmimic: error: ...``, exit 1
  (exit 2 for a stage that is not available yet);
* a usage mistake (unknown option, bad value) -> one line, exit 2;
* Ctrl-C -> exit 130 after the command has flushed its outputs.
"""

from __future__ import annotations

import importlib
import sys

import click

from handmimic import __version__
from handmimic.errors import HandmimicError, NotAvailableYet

# sub-command name -> module under handmimic.commands that defines `command`
_COMMANDS = {
    "demo": "demo",
    "track": "track",
    "calibrate": "calibrate",
    "synth": "synth",
    "sim": "sim",
    "bench": "bench",
}


class _LazyGroup(click.Group):
    """Imports a sub-command's module only when it is used (fast --help, fast start)."""

    def list_commands(self, ctx):
        return sorted(_COMMANDS)

    def get_command(self, ctx, name):
        mod = _COMMANDS.get(name)
        if mod is None:
            return None
        return importlib.import_module(f"handmimic.commands.{mod}").command


@click.group(cls=_LazyGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="handmimic")
def cli():
    """handmimic: a robot hand that imitates a human hand seen by one or two cameras.

    Start with `handmimic demo` (no camera needed). Each sub-command has its own
    --help.
    """


def _error(msg: str, code: int) -> int:
    click.echo(f"handmimic: error: {msg}", err=True)
    return code


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns (and exits with) the exit status."""
    try:
        rv = cli.main(args=argv, prog_name="handmimic", standalone_mode=False)
        code = rv if isinstance(rv, int) else 0
    except NotAvailableYet as e:
        code = _error(str(e), 2)
    except HandmimicError as e:
        code = _error(str(e), 1)
    except click.exceptions.NoArgsIsHelpError as e:  # click >= 8.2
        click.echo(e.ctx.get_help() if e.ctx else str(e))
        code = 0
    except click.UsageError as e:
        hint = f" (see `{e.ctx.command_path} --help`)" if e.ctx else ""
        code = _error(f"{e.format_message()}{hint}", 2)
    except click.ClickException as e:
        code = _error(e.format_message(), e.exit_code or 1)
    except click.exceptions.Abort:
        code = _error("aborted", 130)
    except KeyboardInterrupt:
        code = _error("interrupted", 130)
    except click.exceptions.Exit as e:
        code = e.exit_code
    if argv is None:
        sys.exit(code)
    return code


if __name__ == "__main__":
    main()
