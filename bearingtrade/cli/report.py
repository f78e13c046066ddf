"""The ``report`` command: one design-review report (HTML, Markdown, JSON) of a joint and its measurements."""

from __future__ import annotations

import shlex
import sys
from pathlib import Path
from typing import Annotated, Optional

import typer

from .common import ConfigArg, PluginOpt, SetOpt, app, deliver, guarded, load


@app.command()
@guarded
def report(config: ConfigArg = None,
           out: Annotated[Path, typer.Option("--out", "-o", help="The report folder to write (index.html, report.md "
                                             "with img/, report.json); it must not exist unless --force.",
                                             show_default=False)] = ...,
           data: Annotated[Optional[Path], typer.Option("--data", help="Measurement CSV: adds compare, diagnose and "
                                                        "fit to the report.", show_default=False)] = None,
           trace: Annotated[Optional[Path], typer.Option("--trace", help="Rig trace CSV (time_s, angle_deg, "
                                                         "torque_Nm): adds the hysteresis loop.",
                                                         show_default=False)] = None,
           sigma: Annotated[Optional[str], typer.Option("--sigma", help="Declared measurement uncertainty of --data "
                                                        "(as compare --sigma: 2%, 1e-5Nm, ...).",
                                                        show_default=False)] = None,
           force: Annotated[bool, typer.Option("--force", help="Replace an existing report folder.")] = False,
           quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress messages on stderr.")] = False,
           json_out: Annotated[bool, typer.Option("--json", help="Also print report.json's document on stdout.")] = False,
           plugin: PluginOpt = None, set_: SetOpt = None) -> None:
    """A design-review report: headline, trades, how sure, against measurements, provenance.

    Writes OUT/index.html (self-contained: no network, figures embedded, prints to A4),
    OUT/report.md (the same, figures in OUT/img/) and OUT/report.json (every number). The
    folder is built beside OUT and renamed into place at the end: a failure leaves nothing.
    """
    from ..io.folders import atomic_folder, check_new_folder
    from ..reporting.review import build_review
    from ..reporting.review_render import write_review

    def progress(msg: str) -> None:
        if not quiet:
            print(f"report: {msg}", file=sys.stderr, flush=True)

    joint = load(config, plugin, set_)
    inputs = [config, data, trace, *(joint.plugin_files or [])]
    for what, p in (("--data", data), ("--trace", trace)):
        if p is not None and not p.is_file():
            raise typer.BadParameter(f"{p}: file not found", param_hint=what)
    check_new_folder(out, force, inputs)
    command = "bearingtrade " + " ".join(shlex.quote(a) for a in sys.argv[1:])
    review = build_review(joint, data=data, trace=trace, sigma=sigma, command=command, progress=progress)
    with atomic_folder(out) as tmp:
        write_review(review, tmp, progress)
    progress(f"wrote {out}/index.html, {out}/report.md, {out}/report.json")
    deliver(review.doc, json_out)
