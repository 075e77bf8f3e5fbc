"""The look shared by every vibmodel HTML report (platform report, damping report).

One function builds a whole page, :func:`page`; the helpers :func:`table`, :func:`section`,
:func:`figure` and :func:`json_data` build its parts. Pages are self-contained: styles and scripts
are inline, images are ``data:`` URIs or inline SVG, and a Content-Security-Policy ``<meta>`` forbids
the browser to fetch anything (``default-src 'none'``), so a report opened offline looks the same
and never makes a network request.

Example
-------
>>> from vibmodel.report.style import page, section, table
>>> html = page("damping report", [section("gains", "Controller gains",
...             table(["input", "output", "gain (N·s/m)"], [["v1", "F1", "12.5"]]))])
"""
from __future__ import annotations

import html
import json
import re
from collections.abc import Iterable, Sequence
from typing import Any

#: forbids every fetch: only inline styles/scripts and data: images run
CSP = "default-src 'none'; img-src data:; style-src 'unsafe-inline'; script-src 'unsafe-inline'"

#: added to the script source of a page that compiles embedded WebAssembly (the live report)
WASM_CSP = " 'wasm-unsafe-eval'"

CSS = """
:root{--ink:#1d2430;--muted:#5b6575;--rule:#d5dae1;--accent:#1f5fa8;--bg:#fff;--band:#f4f6f9}
body{font-family:system-ui,-apple-system,"Segoe UI",Roboto,sans-serif;margin:0 auto;padding:1.5em 2em;
 max-width:1150px;color:var(--ink);background:var(--bg);line-height:1.45}
h1{font-size:1.6em;margin:.2em 0;color:#17345c}h2{font-size:1.25em;margin-top:1.6em;border-bottom:2px solid
 var(--rule);padding-bottom:.2em}h3{font-size:1.05em;margin:1em 0 .3em}
p.lead{color:var(--muted);margin-top:0}nav a{margin-right:1em;color:var(--accent);text-decoration:none}
table{border-collapse:collapse;margin:.5em 0 1em;font-size:13px}caption{text-align:left;color:var(--muted);
 padding:.2em 0}td,th{border:1px solid var(--rule);padding:3px 8px;text-align:right}th{background:var(--band);
 text-align:center}td.l,th.l{text-align:left}tbody tr:nth-child(even){background:#fafbfc}
figure{margin:.8em 0}figcaption{color:var(--muted);font-size:13px}img{max-width:100%}
.note{background:var(--band);border-left:4px solid var(--accent);padding:.5em .9em;margin:.6em 0}
.grid{display:flex;flex-wrap:wrap;gap:1em}.grid figure{flex:1 1 330px;border:1px solid var(--rule);
 padding:.4em;border-radius:4px}svg text{font-family:inherit}select,button{font:inherit;padding:2px 6px}
code{background:var(--band);padding:0 3px}
"""


def esc(value: Any) -> str:
    """HTML-escaped ``str(value)`` (quotes too)."""
    return html.escape(str(value), quote=True)


def table(header: Sequence[str], rows: Iterable[Sequence[Any]], caption: str = "", left: int = 1,
          cls: str = "") -> str:
    """An HTML table; the first ``left`` columns are left-aligned (text), the others right-aligned.

    Cells are escaped; pass units in the header (``"p (1/s)"``). Raises ``ValueError`` for no rows:
    a report shows a sentence instead of an empty table.
    """
    rows = [list(r) for r in rows]
    if not rows:
        raise ValueError("a table needs at least one row; write a sentence instead")

    def cell(tag: str, i: int, v: Any) -> str:
        return f"<{tag}{' class=l' if i < left else ''}>{esc(v)}</{tag}>"

    head = "".join(cell("th", i, h) for i, h in enumerate(header))
    body = "".join("<tr>" + "".join(cell("td", i, c) for i, c in enumerate(r)) + "</tr>" for r in rows)
    cap = f"<caption>{esc(caption)}</caption>" if caption else ""
    c = f" class='{esc(cls)}'" if cls else ""
    return f"<table{c}>{cap}<thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def section(sid: str, title: str, body: str) -> str:
    """``<section id=sid>`` with an ``<h2>`` title; ``body`` is trusted HTML."""
    return f"<section id='{esc(sid)}'><h2>{esc(title)}</h2>{body}</section>"


def figure(content: str, caption: str = "", cls: str = "") -> str:
    """``<figure>`` around trusted ``content`` (inline SVG or ``<img>``) with an escaped caption."""
    c = f" class='{esc(cls)}'" if cls else ""
    cap = f"<figcaption>{esc(caption)}</figcaption>" if caption else ""
    return f"<figure{c}>{content}{cap}</figure>"


def png_img(b64: str, alt: str) -> str:
    """``<img>`` of a base64 PNG (a ``data:`` URI: nothing to fetch)."""
    return f"<img alt='{esc(alt)}' src='data:image/png;base64,{b64}'/>"


def json_data(obj: Any, element_id: str = "report-data") -> str:
    """``obj`` as JSON in a ``<script type=application/json>`` element (read by the page's scripts and
    by anyone who wants the numbers); ``</`` is escaped so the data cannot close the element."""
    text = json.dumps(obj, separators=(",", ":"), allow_nan=False, default=float).replace("</", "<\\/")
    return f"<script type='application/json' id='{esc(element_id)}'>{text}</script>"


#: the page script behind :func:`page`'s "JSON" link: the embedded data as a download, no network
_JSON_LINK = """
document.querySelectorAll('a.json-download').forEach(function(a){a.addEventListener('click',function(){
 var el=document.getElementById(a.dataset.src);if(!el)return;
 a.href=URL.createObjectURL(new Blob([el.textContent],{type:'application/json'}));});});
"""


def page(title: str, sections: Sequence[str], subtitle: str = "", scripts: Sequence[str] = (),
         data: Any = None, wasm: bool = False) -> str:
    """A complete, self-contained HTML document in the vibmodel style.

    Parameters
    ----------
    title : str
        Page title and ``<h1>`` (escaped).
    sections : sequence of str
        Trusted HTML blocks, usually from :func:`section`; a navigation bar links their ids.
    subtitle : str
        One escaped line under the title.
    scripts : sequence of str
        Inline JavaScript (trusted), run at the end of the body.
    data : JSON-serialisable, optional
        All the report's numbers, embedded with :func:`json_data` (id ``report-data``) and offered
        as a JSON download link.
    wasm : bool
        Allow the page's scripts to compile embedded WebAssembly (``'wasm-unsafe-eval'`` in the
        content security policy; still no network, no other source).

    Returns
    -------
    str
        The document; it references no file and no URL.
    """
    ids = re.findall(r"<section id='([^']+)'><h2>([^<]+)</h2>", "".join(sections))
    nav = "<nav>" + "".join(f"<a href='#{i}'>{t}</a>" for i, t in ids)
    if data is not None:
        nav += "<a class='json-download' download='report.json' href='#' data-src='report-data'>all numbers (JSON)</a>"
    nav += "</nav>"
    blob = json_data(data) if data is not None else ""
    js = "".join(f"<script>{s}</script>" for s in (*scripts, _JSON_LINK if data is not None else ""))
    sub = f"<p class='lead'>{esc(subtitle)}</p>" if subtitle else ""
    return (f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
            f"<meta http-equiv='Content-Security-Policy' content=\"{CSP + WASM_CSP if wasm else CSP}\">"
            f"<meta name='viewport' content='width=device-width, initial-scale=1'>"
            f"<title>{esc(title)}</title><style>{CSS}</style></head><body><h1>{esc(title)}</h1>{sub}{nav}"
            + "".join(sections) + blob + js + "</body></html>\n")
