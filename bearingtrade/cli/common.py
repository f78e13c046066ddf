"""CLI plumbing shared by every command: the typer app, option types, error handling, output helpers.

Only this package imports typer and rich. Exit codes: 0 success, 2 bad input or usage,
1 internal error (a bug), 130 interrupted, 143/129 terminated by SIGTERM/SIGHUP, 141 the reader
of stdout went away (``| head``); ``margin --require`` adds its own (see the README).

Output rules, for every command:

* tables are laid out by :func:`bearingtrade.cli.render.render_table`: no number is ever cut;
* every user text (joint names, file names, CSV cells) is escaped before it reaches the terminal;
* outputs are checked before any work (:func:`check`): an input file (joint TOML, data CSV, plug-ins)
  is never overwritten, two outputs may not be the same file, a plot's format follows its suffix;
* ``-`` as a CSV/text output means stdout; the tables then go to stderr, so a pipe gets only the CSV;
* no numpy warning reaches the user: they are silenced, and the reports flag what they would warn of.
"""

from __future__ import annotations

import functools
import importlib
import math
import os
import sys
import traceback
import warnings
from pathlib import Path
from typing import Annotated, Any, Callable, Iterable, Optional, Sequence

import typer
import typer.main
from typer.core import TyperGroup

from ..errors import BearingtradeError
from .registry import COMMANDS


def _keep_argument_help() -> None:
    """Show the help of positional arguments (CONFIG, DATA) in ``--help``.

    typer 0.19 (pinned, see pyproject.toml) stores an Argument's help before calling click's
    constructor, and click >= 8.3, which added ``Argument(help=...)``, then resets it to None: the
    Arguments panel shows no text. Set it again after the constructor.
    """
    from typer.core import TyperArgument
    init = TyperArgument.__init__
    if getattr(init, "_keeps_help", False):
        return

    @functools.wraps(init)
    def __init__(self, *args, help=None, **kwargs):  # noqa: A002 - click's keyword
        init(self, *args, help=help, **kwargs)
        if help is not None and getattr(self, "help", None) is None:
            self.help = help
    __init__._keeps_help = True
    TyperArgument.__init__ = __init__


_keep_argument_help()


class LazyGroup(TyperGroup):
    """The root command group, built one command at a time.

    typer builds the click object of every registered command before it runs one; this group
    knows the commands by name (:data:`bearingtrade.cli.registry.COMMANDS`) and imports a command's
    module, and converts its typer function, only when that command is asked for. ``--help`` and
    shell completion ask for all of them, in the registry's order.
    """

    def list_commands(self, ctx) -> list[str]:
        known = list(COMMANDS)
        return known + [n for n in super().list_commands(ctx) if n not in COMMANDS]

    def get_command(self, ctx, cmd_name: str):
        if cmd_name not in self.commands and cmd_name in COMMANDS:
            importlib.import_module(f"{__package__}.{COMMANDS[cmd_name]}")
            for info in app.registered_commands:  # convert only this one: each costs a signature walk
                if (info.name or typer.main.get_command_name(info.callback.__name__)) == cmd_name:
                    self.commands[cmd_name] = typer.main.get_command_from_info(
                        info, pretty_exceptions_short=app.pretty_exceptions_short, rich_markup_mode=app.rich_markup_mode)
                    break
        return self.commands.get(cmd_name)


app = typer.Typer(
    cls=LazyGroup, no_args_is_help=True, pretty_exceptions_enable=False,
    context_settings={"help_option_names": ["-h", "--help"]},
    help="Friction of preloaded angular-contact ball-bearing joints (Todd/Johnson model, Table 1 hinge by default).",
)

# typer >= 0.20 vendors click (typer._click); older releases use click itself. Usage errors pass through
# to typer, which prints them and exits 2.
_USAGE_ERRORS = next(c for c in typer.BadParameter.__mro__ if c.__name__ == "ClickException")
_STATE = {"debug": bool(os.environ.get("BEARINGTRADE_DEBUG")), "stdout_taken": False}
MAX_STEPS = 100_000
MAX_MAP_POINTS = 20_000_000

# ----------------------------------------------------------------------------- option types

ConfigArg = Annotated[Optional[Path], typer.Argument(help="Joint TOML file; omit it for the paper's Table 1 hinge.",
                                                     show_default=False)]
JsonOpt = Annotated[bool, typer.Option("--json", help="Print one JSON document on stdout instead of tables.")]
PluginOpt = Annotated[Optional[list[Path]], typer.Option("--plugin", help="Python file of user effects (repeatable).",
                                                         show_default=False)]
PngOpt = Annotated[Optional[Path], typer.Option("--png", help="Write a plot to this file; the format follows the "
                                                "suffix: .png, .svg or .pdf ('-' is refused: give /dev/stdout to pipe "
                                                "a plot).", show_default=False)]
CsvOpt = Annotated[Optional[Path], typer.Option("--csv", help="Write the numbers as CSV to this file ('-' for "
                                                "stdout).", show_default=False)]
SetOpt = Annotated[Optional[list[str]], typer.Option("--set", help="Override a joint value, KEY=VALUE (repeatable): "
                                                     "a TOML path such as bearing.contact_angle_deg or "
                                                     "effects.seal_drag.torque_Nm, or a bare input name.",
                                                     show_default=False)]
DelimiterOpt = Annotated[Optional[str], typer.Option("--delimiter", help="CSV delimiter: ',', ';' or 'tab' "
                                                     "(default: from the header line).", show_default=False)]
DecimalOpt = Annotated[Optional[str], typer.Option("--decimal", help="Decimal separator of the CSV numbers: '.' or "
                                                   "',' (default: from the data).", show_default=False)]
DetailOpt = Annotated[bool, typer.Option("--detail", "-v", help="Print the full tables (the inputs and their "
                                         "sources, the intermediate quantities) after the headline.")]


# ----------------------------------------------------------------------------- consoles and messages

@functools.cache
def _console_class():
    """rich's Console, but a closed pipe ends with status 141 as JSON output does (rich's own default is 1)."""
    from rich.console import Console

    class _Console(Console):
        def on_broken_pipe(self) -> None:
            from ..io.outputs import _stdout_closed
            self.quiet = True
            _stdout_closed()
    return _Console


def _stderr():
    """Where warnings and errors go; as wide as the terminal (or COLUMNS), else as wide as :func:`console`'s."""
    width = None if sys.stderr.isatty() or os.environ.get("COLUMNS") else _terminal_width() or 200
    return _console_class()(stderr=True, highlight=False, width=width)


def console():
    """Where tables go: stdout, or stderr when a CSV output was given as '-' (stdout carries the CSV)."""
    Console = _console_class()
    if _STATE["stdout_taken"]:
        return Console(stderr=True, highlight=False)
    # On a pipe rich assumes 80 columns. Piped on to a terminal (| tail, | sed), the tables take that
    # terminal's width (from stderr or stdin); a script with no terminal gets the natural width instead.
    width = None if sys.stdout.isatty() or os.environ.get("COLUMNS") else _terminal_width() or 200
    return Console(highlight=False, width=width)


def _terminal_width() -> int | None:
    for stream in (sys.stderr, sys.stdin):
        try:
            if stream is not None and stream.isatty():
                return os.get_terminal_size(stream.fileno()).columns or None
        except (OSError, ValueError, AttributeError):
            continue
    return None


def wrap_width(con) -> int | None:
    """The width prose wraps at: the terminal's (or COLUMNS); None without a terminal (a pipe to a script,
    a file), where each paragraph stays on one line for grep."""
    stream = sys.stderr if getattr(con, "stderr", False) else sys.stdout
    try:
        tty = stream is not None and stream.isatty()
    except (AttributeError, ValueError):
        tty = False
    return con.width if tty or os.environ.get("COLUMNS") or _terminal_width() else None


def _prose(con, text, style: str | None = None, lead: tuple[str, str] | None = None) -> None:
    """Escaped text wrapped at word boundaries to the terminal's width (a word longer than a line folds)."""
    from rich.text import Text
    from .render import safe_text
    body = Text(safe_text(text, markup=False), style=style or "")
    if lead is not None:
        body = Text.assemble(Text(lead[0], style=lead[1]), " ", body)
    if wrap_width(con) is None:
        con.print(body, soft_wrap=True)
    else:
        con.print(body, overflow="fold")


def warn(msg: str) -> None:
    _prose(_stderr(), msg, lead=("warning:", "yellow"))


def fail(msg: str, code: int = 2):
    _prose(_stderr(), msg, lead=("error:", "bold red"))
    raise typer.Exit(code)


def say(con, text: str, style: str | None = None) -> None:
    """A paragraph of plain (escaped) text, wrapped at word boundaries to the console width: never cut."""
    _prose(con, text, style)


def _hanging(text: str, width: int, first: str, indent: int) -> list[str]:
    """``text`` wrapped at spaces to ``width`` after ``first``, continuation lines indented by ``indent``."""
    import re
    import textwrap
    glued = re.sub(r"(\d) (%|N\*m|oz-in|deg|GPa|N/um|N\b|mm|um)", "\\1\x00\\2", text)  # a number keeps its unit
    lines = textwrap.wrap(glued, width=max(width, indent + 12), initial_indent=first, subsequent_indent=" " * indent,
                          break_long_words=True, break_on_hyphens=False) or [first.rstrip()]
    return [line.replace("\x00", " ") for line in lines]


def _print_lines(con, lines: list[str], style: str | None = None) -> None:
    from rich.text import Text
    soft = wrap_width(con) is None
    for line in lines:
        # without a terminal a line stays whole (soft wrap); rich's overflow="fold" would cut it at the
        # console's width there, so it is asked for only where the lines were wrapped to that width
        if soft:
            con.print(Text(line, style=style or ""), crop=False, soft_wrap=True)
        else:
            con.print(Text(line, style=style or ""), overflow="fold", crop=False)


def bullets(con, lead: str, items: Sequence[str], style: str | None = None) -> None:
    """``lead`` then one ``- item`` per line, each wrapped at words with a hanging indent."""
    from .render import safe_text
    if lead:
        say(con, lead, style)
    width = wrap_width(con) or 10 ** 6
    for item in items:
        _print_lines(con, _hanging(safe_text(item, markup=False), width, "  - ", 4), style)


def headline(con, title: str, items: Sequence[tuple[str, str]], notes: Sequence[str] = ()) -> None:
    """The answer first: a bold ``title``, then one ``label  value`` line per item, then ``notes`` (yellow).

    Values wrap at spaces under their own column (a number is never cut).
    """
    from .render import safe_text
    say(con, title, "bold")
    width = wrap_width(con) or 10 ** 6
    label_w = min(max([len(k) for k, _ in items] or [1]), max(8, min(width, con.width) // 3))
    for k, v in items:
        k, v = safe_text(k, markup=False), safe_text(v, markup=False)
        first = f"  {k:<{label_w}}  "
        if len(first) > label_w + 4:           # a long label: the value starts on the next line
            _print_lines(con, [first.rstrip()])
            first = " " * (label_w + 4)
        _print_lines(con, _hanging(v, width, first, label_w + 4))
    for n in notes:
        _print_lines(con, _hanging(safe_text(n, markup=False), width, "  ! ", 4), "yellow")


def sentences(text: str) -> list[str]:
    """``text`` cut into its sentences and ``;``-clauses, outside parentheses (a verdict as bullets)."""
    out, depth, start = [], 0, 0
    i = 0
    while i < len(text):
        ch = text[i]
        if ch in "([":
            depth += 1
        elif ch in ")]":
            depth = max(0, depth - 1)
        elif depth == 0 and ch in ".;:" and text[i + 1:i + 2] == " " and (
                ch == ";" or (ch == "." and text[i + 2:i + 3].isupper())):
            part = text[start:i + (1 if ch == "." else 0)].strip()
            if part:
                out.append(part)
            start = i + 2
        i += 1
    tail = text[start:].strip()
    if tail:
        out.append(tail)
    return out


def detail_hint(con, what: str) -> None:
    """The last line of a default (headline) output: what ``--detail`` adds."""
    say(con, f"--detail (-v) adds {what}; --json gives every number.", "dim")


def show(con, title: str, columns, rows, styles=None) -> None:
    """A table that never cuts a number (:func:`bearingtrade.cli.render.render_table`)."""
    from .render import render_table
    render_table(con, title, columns, rows, styles=styles)


def guarded(func: Callable) -> Callable:
    """Project errors -> a message and exit 2; SIGTERM/SIGHUP -> 128+signum; a closed stdout -> 141 quietly;
    anything else -> a one-line bug report and exit 1 (``--debug`` shows the traceback). numpy's floating
    point warnings are silenced: reports flag what they would have warned of."""
    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        from ..io.outputs import Terminated, _stdout_closed
        _STATE["stdout_taken"] = False
        if sys.stdout is None:  # started with stdout closed (cmd >&-): nothing could be printed
            fail("standard output is closed: nothing can be printed (redirect it to a file or /dev/null)", 2)
        import numpy as np
        try:
            with np.errstate(all="ignore"), warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                result = func(*args, **kwargs)
                sys.stdout.flush()  # a full disk behind stdout shows here, not in the interpreter's exit
                return result
        except Terminated as exc:
            _stderr().print(f"terminated ({exc})" if str(exc) else "terminated")
            raise typer.Exit(exc.code) from None
        except (typer.Exit, typer.Abort, SystemExit, _USAGE_ERRORS):
            raise
        except BrokenPipeError:
            _stdout_closed()
        except OSError as exc:
            if not _stdout_failed(exc):
                if _STATE["debug"]:
                    traceback.print_exc()
                fail(f"internal error ({type(exc).__name__}: {exc}). This is a bug in bearingtrade: please report "
                     f"it with the command you ran; --debug shows the traceback.", 1)
            _discard_stdout()
            fail(f"cannot write to standard output: {exc.strerror or exc}", 2)
        except BearingtradeError as exc:
            if _STATE["debug"]:
                traceback.print_exc()
            fail(str(exc), 2)
        except KeyboardInterrupt:
            _stderr().print("interrupted")
            raise typer.Exit(130) from None
        except RecursionError:
            fail("input nested too deeply to read", 2)
        except Exception as exc:  # noqa: BLE001
            if _STATE["debug"]:
                traceback.print_exc()
            fail(f"internal error ({type(exc).__name__}: {exc}). This is a bug in bearingtrade: please report it "
                 f"with the command you ran; --debug shows the traceback.", 1)
    return wrapper


def _stdout_failed(exc: OSError) -> bool:
    """Did ``exc`` come from writing stdout (a full disk or device behind a redirect)?"""
    import errno
    if exc.errno not in (errno.ENOSPC, errno.EFBIG, errno.EIO, errno.EBADF, errno.EDQUOT):
        return False
    try:
        sys.stdout.flush()
    except OSError:
        return True
    return exc.errno in (errno.ENOSPC, errno.EFBIG, errno.EDQUOT)


def _discard_stdout() -> None:
    """Point stdout at /dev/null so the interpreter's final flush cannot fail again."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError, AttributeError):
        pass


def emit_json(doc: Any, stream_keys: tuple[str, ...] = ()) -> None:
    """Print one JSON document on stdout (:func:`bearingtrade.io.json_out.write_json`: strict JSON, NaN
    becomes null, large arrays are written in one call each and a 2-D one row by row, so a huge map or a
    10^6-row table never exists as Python lists). ``stream_keys`` is kept for the callers: every large
    array streams now."""
    from ..io.json_out import write_json
    from ..io.outputs import quiet_broken_pipe
    with quiet_broken_pipe():
        sys.stdout.flush()
        out = getattr(sys.stdout, "buffer", None)
        if out is None:  # a text-only stdout (a test's StringIO): encode through it
            import io
            out = io.BytesIO()
            write_json(doc, out)
            sys.stdout.write(out.getvalue().decode())
            return
        write_json(doc, out)
        out.flush()


# ----------------------------------------------------------------------------- joints, outputs

def load(config: Optional[Path], plugins: Optional[list[Path]] = None, sets: Optional[list[str]] = None):
    """The joint: the TOML (Table 1 when None), with ``--plugin`` files and ``--set`` overrides."""
    from ..io.config import load_joint
    return load_joint(config, plugins=plugins or (), overrides=sets or ())


def show_warnings(warnings_: list) -> None:
    for w in warnings_:
        warn(w["message"] if isinstance(w, dict) else w)


def check(outputs: dict, inputs: Iterable = (), joint=None, *, force: Iterable[str] = (), plots: Iterable[str] = (),
          json_out: bool = False, can_force: bool = True) -> dict:
    """Check every output of a command before doing any work (:func:`bearingtrade.io.outputs.check_outputs`).

    ``outputs`` maps option names to paths (or None). Inputs (the joint TOML, the data CSV) may be
    overwritten only by the options in ``force``; plug-in files never. A CSV given as ``-`` takes stdout,
    so tables go to stderr then, and JSON cannot share it.
    """
    from ..io.outputs import check_outputs, is_stdout
    protected = list(joint.plugin_files) if joint is not None else []
    outs = dict(outputs)
    if json_out:
        outs["--json"] = "-"
    checked = check_outputs(outs, [p for p in inputs if p is not None], set(force), protected=protected,
                            plots=set(plots), can_force=can_force)
    checked.pop("--json", None)
    _STATE["stdout_taken"] = any(p is not None and is_stdout(p) for p in checked.values())
    return checked


def deliver(report: Any, json_out: bool, *, csv: Optional[Path] = None, write_csv: Callable | None = None,
            png: Optional[Path] = None, plot: Callable | None = None, stream_keys: tuple[str, ...] = ()) -> bool:
    """Write the CSV and the plot a command was asked for, then the JSON document if ``--json``.

    Returns True when the JSON was printed (the command then prints nothing else).
    """
    if csv and write_csv is not None:
        write_csv(csv)
    if png and plot is not None:
        plot(report, png)
    if json_out:
        emit_json(report, stream_keys=stream_keys)
        return True
    return False


def said_written(con, **paths: Optional[Path]) -> None:
    """Tell the user which output files were written (not the ones that went to stdout)."""
    from ..io.outputs import is_stdout
    for what, path in paths.items():
        if path and not is_stdout(path):
            say(con, f"wrote {what} {path}")


# ----------------------------------------------------------------------------- numbers and options

def sig(x, n: int = 4) -> str:
    """``x`` to ``n`` significant figures; '-' for a missing or non-finite value (never 'nan')."""
    import numpy as np
    if x is None or not isinstance(x, (int, float, np.integer, np.floating)) or not math.isfinite(float(x)):
        return "-"
    return f"{float(x):.{n}g}"


def sci(x, n: int = 4) -> str:
    """``x`` in scientific notation with ``n`` decimals; '-' for a missing or non-finite value."""
    if x is None or not math.isfinite(float(x)):
        return "-"
    return f"{float(x):.{n}e}"


def parse_floats(text: str, name: str, positive: bool = True, limit: float | None = None) -> list[float]:
    """A comma-separated list of finite numbers (``> 0`` when ``positive``, at most ``limit``)."""
    items = text.replace(";", ",").split(",")
    if len(items) > 1 and any(not v.strip() for v in items):
        raise typer.BadParameter(f"{text!r}: an empty item (two commas, or one at an end); give numbers separated "
                                 f"by single commas", param_hint=name)
    try:
        vals = [float(v) for v in items if v.strip()]
    except ValueError:
        raise typer.BadParameter(f"{text!r} is not a comma-separated list of numbers", param_hint=name) from None
    if not vals:
        raise typer.BadParameter("give at least one number", param_hint=name)
    if any(not math.isfinite(v) or (positive and v <= 0) for v in vals):
        raise typer.BadParameter(f"{text!r}: every value must be a finite number" + (" > 0" if positive else ""),
                                 param_hint=name)
    if limit is not None and any(abs(v) > limit for v in vals):
        raise typer.BadParameter(f"{text!r}: every value must lie in (0, {limit:g}]", param_hint=name)
    return vals


def given_options(*params: str) -> list[str]:
    """The options among ``params`` (function parameter names) that the command line gave, as their flags."""
    import click
    from click.core import ParameterSource
    ctx = click.get_current_context(silent=True)
    if ctx is None:
        return []
    flags = {p.name: p.opts[0] for p in ctx.command.params}
    return [flags.get(p, p) for p in params
            if ctx.get_parameter_source(p) in (ParameterSource.COMMANDLINE, ParameterSource.ENVIRONMENT)]


def exclusive(chosen: str, others: Sequence[str], *params: str) -> None:
    """Refuse options that ``chosen`` replaces (they would be ignored silently)."""
    clash = given_options(*params)
    if clash:
        raise typer.BadParameter(f"{chosen} replaces {', '.join(others)}, but {', '.join(clash)} "
                                 f"{'was' if len(clash) == 1 else 'were'} given too; give one or the other",
                                 param_hint=chosen)


def linspace_checked(lo: float, hi: float, steps: int, name: str, *, positive: bool = False,
                     words: tuple[str, str, str] = ("--from", "--to", "--steps")):
    """``steps`` points from ``lo`` to ``hi``; messages name the options as ``words`` spells them (FROM, TO, N of
    a ``--beta FROM:TO:N`` range, with ``name`` as the option)."""
    w_from, w_to, w_steps = words
    steps_hint = "--steps" if w_steps == "--steps" else name
    import numpy as np
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise typer.BadParameter(f"{w_from} and {w_to} must be finite", param_hint=name)
    if hi <= lo:
        raise typer.BadParameter(f"empty or reversed range: {w_from} {lo:g} must be below {w_to} {hi:g}",
                                 param_hint=name)
    if steps < 2:
        raise typer.BadParameter(f"{w_steps} {steps}: a sweep needs at least 2 points", param_hint=steps_hint)
    if steps > MAX_STEPS:
        raise typer.BadParameter(f"{w_steps} {steps} exceeds the cap of {MAX_STEPS}", param_hint=steps_hint)
    if positive and lo <= 0:
        raise typer.BadParameter(f"{w_from} {lo:g}: must be > 0", param_hint=name)
    return np.linspace(lo, hi, steps)


def parse_range(text: str, name: str, lo_limit: float | None = None, hi_limit: float | None = None):
    parts = text.split(":")
    if len(parts) != 3:
        raise typer.BadParameter(f"{text!r}: give FROM:TO:N", param_hint=name)
    try:
        lo, hi, n = float(parts[0]), float(parts[1]), int(parts[2])
    except ValueError:
        raise typer.BadParameter(f"{text!r}: FROM and TO must be numbers and N a whole number", param_hint=name) from None
    grid = linspace_checked(lo, hi, n, name, words=("FROM", "TO", "N ="))
    if (lo_limit is not None and lo <= lo_limit) or (hi_limit is not None and hi >= hi_limit):
        raise typer.BadParameter(f"{text!r}: must lie in ({lo_limit:g}, {hi_limit if hi_limit else 'inf'})",
                                 param_hint=name)
    return grid


def _version(value: bool) -> None:
    if value:
        from ..version import __version__
        typer.echo(f"bearingtrade {__version__}")
        raise typer.Exit(0)


@app.callback()
def _root(debug: Annotated[bool, typer.Option("--debug", help="Show tracebacks of internal errors.")] = False,
          version: Annotated[bool, typer.Option("--version", help="Print the version and exit.", is_eager=True,
                                                callback=_version)] = False) -> None:
    _STATE["debug"] = debug or bool(os.environ.get("BEARINGTRADE_DEBUG"))
