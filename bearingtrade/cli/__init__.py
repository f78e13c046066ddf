"""The bearingtrade command line: a thin typer layer over the library.

Every command parses its options, makes one library call and renders the result: rich tables
by default, one JSON document with ``--json``. Commands are grouped by module: :mod:`.trade`
(torque, sweeps, optimum, breakaway, map) and :mod:`.measure` (effects, compare, diagnose, fit).
"""

from . import measure, studies, trade  # noqa: F401  (registers the commands)
from . import traces  # noqa: F401  (registers loop and simulate)
from . import report  # noqa: F401  (registers report)
from .common import app


def main() -> None:
    """Console-script entry point."""
    app()
