"""Which module holds each command, in the order ``--help`` lists them (the order of use).

The command line builds only the command that runs: :class:`bearingtrade.cli.common.LazyGroup`
imports a command's module the first time that command is asked for (to run it, or to list it in
``--help`` or a shell completion), so ``bearingtrade torque`` never imports the measurement, trace
or study commands. To add a command: write it in a module of this package with ``@app.command()``
and add one line here (name -> module); ``tests/test_cli_registry.py`` checks that the two agree.
"""

#: command name -> module of bearingtrade.cli that registers it, in the order ``--help`` shows them:
#: the torque first, then the trade studies, measurement, rig traces, uncertainty, the review report, the
#: effects last.
COMMANDS: dict[str, str] = {
    "torque": "trade",
    "sweep-angle": "trade",
    "sweep-preload": "trade",
    "optimize-beta": "trade",
    "breakaway": "trade",
    "map": "trade",
    "compare": "measure",
    "diagnose": "measure",
    "fit": "measure",
    "loop": "traces",
    "simulate": "traces",
    "uncertainty": "studies",
    "sensitivity": "studies",
    "margin": "studies",
    "report": "report",
    "effects": "measure",
}
