"""Regenerate (or check) every command output shown in the README and the docs pages, from the tool itself.

The pages are README.md and every ``docs/*.md``, each processed on its own, in that order (a page's
steps may read what its own earlier steps wrote, never another page's). A block that starts with ``<!-- output -->`` on the line before a ```` ```console ````
fence is rerun: each line that starts with ``$ `` is a shell command, run from the repository's
root in an 80-column terminal (``COLUMNS=80``, no colour) with ``.venv/bin`` first on PATH, and
the lines after it, up to the next ``$ `` line or the closing fence, are replaced with what it
printed (stdout and stderr, in order). A command's exit status other than 0 is shown as
``[exit N]`` after its output. Commands run in the order they appear, so a step may read what
an earlier one wrote (``fit --write``); their scratch files live in ``plots/`` (ignored by git), which
the README's own ``mkdir -p plots`` makes. Each command runs in plain ``bash -c`` (no ``pipefail``),
as in a user's shell, so ``$?`` after a pipe is the last command's status there too.

    python docs/readme_outputs.py           # rewrite README.md and docs/*.md in place (and the pictures they name)
    python docs/readme_outputs.py --check   # exit 1 and show a diff if any block is stale
    python docs/readme_outputs.py docs/measurements.md   # one page only

Only this script writes the pages' outputs, so what they show is what the tool printed.
"""
from __future__ import annotations

import difflib
import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MARK = "<!-- output -->"
FENCE = re.compile(r"^```console\s*$")


def run(command: str) -> list[str]:
    """What ``command`` prints in an 80-column terminal, as lines (with ``[exit N]`` on failure)."""
    env = dict(os.environ, COLUMNS="80", LINES="50", NO_COLOR="1", TERM="dumb", PYTHONHASHSEED="0")
    env.pop("FORCE_COLOR", None)
    env["PATH"] = f"{ROOT / '.venv' / 'bin'}{os.pathsep}{env.get('PATH', '')}"
    p = subprocess.run(["bash", "-c", command], cwd=ROOT, env=env, stdout=subprocess.PIPE,
                       stderr=subprocess.STDOUT, text=True, timeout=600)
    lines = [ln.rstrip() for ln in p.stdout.rstrip("\n").split("\n")] if p.stdout.strip() else []
    if p.returncode != 0:
        lines.append(f"[exit {p.returncode}]")
    return lines


def regenerate(text: str) -> str:
    """The README with every marked console block rerun."""
    lines = text.split("\n")
    out: list[str] = []
    i = 0
    while i < len(lines):
        out.append(lines[i])
        if lines[i].strip() == MARK and i + 1 < len(lines) and FENCE.match(lines[i + 1]):
            out.append(lines[i + 1])
            j = i + 2
            while j < len(lines) and not lines[j].startswith("```"):
                if lines[j].startswith("$ "):
                    out.append(lines[j])
                    out.extend(run(lines[j][2:]))
                j += 1
            i = j
            continue
        i += 1
    return "\n".join(out)


def pages(argv: list[str]) -> list[Path]:
    """The pages named on the command line, or README.md and every docs page."""
    named = [ROOT / a for a in argv if not a.startswith("-")]
    return named or [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def main(argv: list[str]) -> int:
    (ROOT / "plots").mkdir(exist_ok=True)  # the scratch folder every page's steps may write to
    stale = 0
    for page in pages(argv):
        name = str(page.relative_to(ROOT))
        old = page.read_text(encoding="utf-8")
        if MARK not in old:
            continue
        new = regenerate(old)
        if "--check" in argv:
            if new != old:
                sys.stdout.writelines(difflib.unified_diff(old.splitlines(True), new.splitlines(True), name,
                                                           f"{name} (regenerated)"))
                stale += 1
            continue
        if new != old:
            page.write_text(new, encoding="utf-8")
        print(f"{name}: outputs {'regenerated' if new != old else 'unchanged'}")
    if "--check" in argv:
        print(f"{stale} page(s) stale" if stale else "every page's outputs are current")
        return 1 if stale else 0
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
