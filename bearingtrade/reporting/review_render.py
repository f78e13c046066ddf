"""The review document rendered three ways: ``index.html`` (self-contained), ``report.md`` and ``report.json``.

The renderers only lay out what :func:`bearingtrade.reporting.review.build_review` put in the
document: every number appears as the text of its cell, so the three outputs agree by
construction. The HTML embeds its figures as ``data:`` URIs and its style sheet inline, loads
nothing from the network, fits a 1024-px window and prints to A4 (print CSS).
"""

from __future__ import annotations

import base64
import html
import json
from pathlib import Path
from typing import Any, Callable

from .review import Review

FIGURES = "img"  # the Markdown's images, beside report.md

CSS = """
:root { --ink: #1c2330; --dim: #5b6472; --line: #d7dce3; --bg: #f5f7fa; --ok: #1d7a3e; --bad: #b3261e;
        --warn: #8a5a00; --accent: #1f4e8c; }
* { box-sizing: border-box; }
html { font-size: 15px; }
body { margin: 0; color: var(--ink); background: #fff; line-height: 1.45;
       font-family: system-ui, -apple-system, "Segoe UI", Roboto, "DejaVu Sans", sans-serif; }
main { max-width: 980px; margin: 0 auto; padding: 0 20px 40px; }
header.top { border-bottom: 3px solid var(--accent); padding: 18px 0 10px; margin-bottom: 6px; }
header.top h1 { font-size: 1.55rem; margin: 0 0 4px; }
header.top .meta { color: var(--dim); font-size: 0.85rem; overflow-wrap: anywhere; }
nav.toc { font-size: 0.85rem; margin: 8px 0 16px; display: flex; flex-wrap: wrap; gap: 4px 14px; }
nav.toc a { color: var(--accent); text-decoration: none; }
.cards { display: grid; grid-template-columns: repeat(auto-fill, minmax(200px, 1fr)); gap: 10px; margin: 10px 0 18px; }
.card { border: 1px solid var(--line); border-radius: 6px; padding: 10px 12px; background: var(--bg); min-width: 0; }
.card .label { font-size: 0.78rem; color: var(--dim); text-transform: uppercase; letter-spacing: .03em; }
.card .value { font-size: 1.2rem; font-weight: 600; font-variant-numeric: tabular-nums; overflow-wrap: anywhere; }
.card .value.second { font-size: 0.9rem; font-weight: 400; color: var(--dim); }
.status { display: inline-block; font-size: 0.72rem; font-weight: 700; padding: 1px 7px; border-radius: 9px;
          margin-left: 4px; vertical-align: 2px; background: #e6e9ee; color: var(--dim); }
.status.pass { background: #dff3e5; color: var(--ok); } .status.FAIL { background: #fbe3e1; color: var(--bad); }
section { margin-top: 26px; }
h2 { font-size: 1.25rem; border-bottom: 1px solid var(--line); padding-bottom: 3px; margin: 0 0 10px; }
h3 { font-size: 0.95rem; margin: 16px 0 6px; }
p { margin: 6px 0; overflow-wrap: anywhere; }
p.note { color: var(--dim); font-size: 0.85rem; }
.missing { border-left: 4px solid var(--warn); background: #fff6e0; padding: 6px 10px; margin: 8px 0;
           font-size: 0.9rem; overflow-wrap: anywhere; }
.missing b { color: var(--warn); }
.missing ul { margin: 2px 0 0; padding-left: 20px; }
.verdict { border-left: 4px solid var(--accent); background: #eaf1fb; padding: 8px 12px; margin: 10px 0;
           overflow-wrap: anywhere; }
figure { margin: 12px 0; break-inside: avoid; page-break-inside: avoid; }
figure img { display: block; max-width: 100%; height: auto; border: 1px solid var(--line); }
figcaption { font-size: 0.82rem; color: var(--dim); margin-top: 3px; }
table { border-collapse: collapse; width: 100%; font-size: 0.82rem; margin: 4px 0 8px; table-layout: auto;
        break-inside: auto; }
th, td { border-bottom: 1px solid var(--line); padding: 3px 6px; text-align: left; vertical-align: top;
         overflow-wrap: anywhere; word-break: break-word; }
th { background: var(--bg); font-weight: 600; overflow-wrap: normal; word-break: normal; }
td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
tr.warn td { color: var(--warn); }
.tnote { font-size: 0.78rem; color: var(--dim); margin-top: -4px; }
code, .hash { font-family: ui-monospace, "DejaVu Sans Mono", monospace; font-size: 0.78rem; word-break: break-all; }
footer { margin-top: 30px; color: var(--dim); font-size: 0.8rem; border-top: 1px solid var(--line); padding-top: 6px; }
@page { size: A4; margin: 14mm 12mm; }
@media print {
  html { font-size: 10.5pt; } main { max-width: none; padding: 0; } nav.toc { display: none; }
  section { break-before: auto; } h2, h3 { break-after: avoid; page-break-after: avoid; }
  .card, .missing, .verdict { background: none !important; }
  figure img { max-height: 120mm; width: auto; max-width: 100%; border: none; }
  a { color: inherit; text-decoration: none; }
  tr { break-inside: avoid; }
}
"""


# ----------------------------------------------------------------------------- HTML

def _e(s: Any) -> str:
    return html.escape(str(s), quote=True)


def _cell_html(c: Any, tag: str = "td") -> str:
    if isinstance(c, dict):
        attrs = f' data-key="{_e(c["key"])}"' if c.get("key") else ""
        if c.get("v") is not None and not isinstance(c["v"], str):
            attrs += f' data-value="{_e(repr(c["v"]))}"'
        return f'<{tag} class="num"{attrs}>{_e(c["t"])}</{tag}>'
    return f"<{tag}>{_e(c)}</{tag}>"


def _table_html(t: dict) -> str:
    head = "".join(f"<th>{_e(c)}</th>" for c in t["columns"])
    body = "".join("<tr>" + "".join(_cell_html(c) for c in row) + "</tr>" for row in t["rows"])
    note = f'<p class="tnote">{_e(t["note"])}</p>' if t.get("note") else ""
    return f'<h3>{_e(t["title"])}</h3><table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>{note}'


def _card_html(card: dict) -> str:
    status = card.get("status")
    badge = f' <span class="status {_e(status)}">{_e(status)}</span>' if status else ""
    vals = "".join(f'<div class="value{" second" if i else ""}"{_key_attrs(c)}>{_e(c["t"])}</div>'
                   for i, c in enumerate(card["cells"]))
    return f'<div class="card"><div class="label">{_e(card["label"])}{badge}</div>{vals}</div>'


def _key_attrs(c: dict) -> str:
    out = f' data-key="{_e(c["key"])}"' if c.get("key") else ""
    if c.get("v") is not None:
        out += f' data-value="{_e(repr(c["v"]))}"'
    return out


def render_html(doc: dict[str, Any], images: dict[str, bytes]) -> str:
    """The self-contained page: inline CSS, figures as data: URIs, no script, no external reference."""
    parts = [f'<!DOCTYPE html><html lang="en"><head><meta charset="utf-8">'
             f'<meta name="viewport" content="width=device-width, initial-scale=1">'
             f'<meta http-equiv="Content-Security-Policy" content="default-src \'none\'; img-src data:; '
             f'style-src \'unsafe-inline\'">'
             f'<title>{_e(doc["title"])}</title><style>{CSS}</style></head><body><main>',
             f'<header class="top"><h1>{_e(doc["title"])}</h1><div class="meta">{_e(doc["config"])} · bearingtrade '
             f'{_e(doc["version"])} · {_e(doc["generated_utc"])}</div></header>',
             '<nav class="toc">' + "".join(f'<a href="#{_e(s["id"])}">{i + 1}. {_e(s["title"])}</a>'
                                            for i, s in enumerate(doc["sections"])) + "</nav>"]
    parts.append('<div class="cards" id="key-figures">' + "".join(_card_html(c) for c in doc["headline"]) + "</div>")
    for i, s in enumerate(doc["sections"]):
        parts.append(f'<section id="{_e(s["id"])}"><h2>{i + 1}. {_e(s["title"])}</h2>')
        notes = []
        for j, p in enumerate(s["paragraphs"]):
            if p.startswith("note:") or (s["id"] == "headline" and j > 0):
                notes.append(f'<p class="note">{_e(p)}</p>')
            else:
                parts.append(f"<p>{_e(p)}</p>")
        if s.get("verdict"):
            v = s["verdict"]
            parts.append(f'<div class="verdict"><b>{_e(v["label"])}:</b> {_e(v["text"])}</div>')
        if len(s["missing"]) == 1:
            parts.append(f'<div class="missing"><b>What to add:</b> {_e(s["missing"][0])}</div>')
        elif s["missing"]:
            parts.append('<div class="missing"><b>What to add:</b><ul>' + "".join(f"<li>{_e(m)}</li>" for m in
                                                                               s["missing"]) + "</ul></div>")
        for f in s["figures"]:
            data = base64.b64encode(images[f["file"]]).decode("ascii")
            parts.append(f'<figure><img src="data:image/png;base64,{data}" alt="{_e(f["caption"])}">'
                         f'<figcaption>{_e(f["caption"])}</figcaption></figure>')
        parts += notes
        for t in s["tables"]:
            parts.append(_table_html(t))
        parts.append("</section>")
    parts.append(f'<footer>report.json holds every number of this page; report.md the same content as Markdown. '
                 f'Generated by bearingtrade {_e(doc["version"])}.</footer></main></body></html>')
    return "\n".join(parts) + "\n"


# ----------------------------------------------------------------------------- Markdown

def _md(s: Any) -> str:
    return str(s).replace("|", "\\|").replace("\n", " ")


def _md_cell(c: Any) -> str:
    return _md(c["t"] if isinstance(c, dict) else c)


def render_markdown(doc: dict[str, Any]) -> str:
    """The same content as Markdown (GitHub tables), the figures as files in ``img/`` beside it."""
    out = [f"# {doc['title']}", "", f"{doc['config']} · bearingtrade {doc['version']} · {doc['generated_utc']}", "",
           "| key figure | value | |", "|---|---|---|"]
    for c in doc["headline"]:
        label = c["label"] + (f" ({c['status']})" if c.get("status") else "")
        out.append(f"| {_md(label)} | " + " | ".join(_md_cell(x) for x in c["cells"][:2])
                   + (" |" if len(c["cells"]) > 1 else " | |"))
    for i, s in enumerate(doc["sections"]):
        out += ["", f"## {i + 1}. {s['title']}", ""]
        for m in s["missing"]:
            out += [f"> **What to add:** {m}", ""]
        for p in s["paragraphs"]:
            out += [p, ""]
        if s.get("verdict"):
            out += [f"**{s['verdict']['label']}:** {s['verdict']['text']}", ""]
        for f in s["figures"]:
            out += [f"![{_md(f['caption'])}]({FIGURES}/{f['file']})", "", f"*{f['caption']}*", ""]
        for t in s["tables"]:
            out += [f"**{t['title']}**", "", "| " + " | ".join(_md(c) for c in t["columns"]) + " |",
                    "|" + "---|" * len(t["columns"])]
            out += ["| " + " | ".join(_md_cell(c) for c in row) + " |" for row in t["rows"]]
            if t.get("note"):
                out += ["", f"*{t['note']}*"]
            out.append("")
    return "\n".join(out).rstrip() + "\n"


# ----------------------------------------------------------------------------- the folder

def write_review(review: Review, folder: Path, progress: Callable[[str], None] | None = None) -> dict[str, Path]:
    """Draw the figures and write ``index.html``, ``report.md`` (with ``img/``) and ``report.json`` into ``folder``
    (an empty folder: the CLI hands the hidden sibling of :func:`bearingtrade.io.folders.atomic_folder`)."""
    say = progress or (lambda _m: None)
    doc = review.doc
    img = folder / FIGURES
    img.mkdir()
    images: dict[str, bytes] = {}
    for name, draw in review.plots.items():
        say(f"figure {name}")
        draw(img / name)
        images[name] = (img / name).read_bytes()
    say("index.html, report.md, report.json")
    (folder / "index.html").write_text(render_html(doc, images), encoding="utf-8")
    (folder / "report.md").write_text(render_markdown(doc), encoding="utf-8")
    (folder / "report.json").write_text(json.dumps(doc, indent=1, allow_nan=False) + "\n", encoding="utf-8")
    return {"html": folder / "index.html", "markdown": folder / "report.md", "json": folder / "report.json"}
