"""The bearingtrade command line: a thin typer layer over the library.

Every command parses its options, makes one library call and renders the result: rich tables
by default, one JSON document with ``--json``. Commands are grouped by module: :mod:`.trade`
(torque, sweeps, optimum, breakaway, map), :mod:`.measure` (compare, diagnose, fit, effects),
:mod:`.traces` (loop, simulate), :mod:`.studies` (uncertainty, sensitivity, margin) and :mod:`.report`
(the design-review report).

Only the command that runs is built: :data:`.registry.COMMANDS` names each command's module, in the
order ``--help`` lists them, and the module is imported when its command is asked for. A new
command is one line there.
"""

from .common import app


def main() -> None:
    """Console-script entry point."""
    app()
