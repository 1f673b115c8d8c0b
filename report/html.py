"""index.html from REPORT.md: a small converter for the Markdown this report writes (pure text).

Handled: ATX headings (``#`` .. ``######``, with ids for the table of contents), pipe tables,
images on their own line (``![alt](src)``), bullet lists (``- ``), display maths on one line
(``$$ ... $$``), paragraphs, and inline ``code``, **bold**, *italic*, [links](href) and $maths$
(maths is kept verbatim for MathJax, loaded from a CDN; without it the TeX source shows). Every text
is HTML-escaped, so the output is well-formed whatever the cells contain.
"""
from __future__ import annotations

import html
import re

_INLINE = re.compile(r"(`[^`]+`|\$[^$]+\$|\*\*[^*]+\*\*|\*[^*\s][^*]*\*|!?\[[^\]]*\]\([^)\s]+\))")
_IMAGE = re.compile(r"^!\[([^\]]*)\]\(([^)\s]+)\)\s*$")
_CSS = """
body { font-family: system-ui, sans-serif; max-width: 1200px; margin: 2em auto; padding: 0 1em;
       line-height: 1.45; color: #222; }
table { border-collapse: collapse; margin: 0.8em 0; font-size: 0.86em; }
th, td { border: 1px solid #bbb; padding: 0.25em 0.5em; vertical-align: top; }
th { background: #eef2f7; }
tr:nth-child(even) td { background: #fafafa; }
img { max-width: 100%; border: 1px solid #ddd; }
figure { margin: 1em 0; }
code { background: #f3f3f3; padding: 0 0.2em; }
.math { overflow-x: auto; }
nav { font-size: 0.9em; }
"""


def slug(text: str) -> str:
    """Anchor id of a heading.

    >>> slug("3. Fractionalization (Fig. 2)")
    '3-fractionalization-fig-2'
    """
    s = re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-")
    return s or "section"


def inline(text: str) -> str:
    """Inline Markdown of one line to HTML (escaped).

    >>> inline("a *b* `c<d` $x_1$ [t](u.md)")
    'a <em>b</em> <code>c&lt;d</code> $x_1$ <a href="u.md">t</a>'
    """
    out = []
    pos = 0
    for m in _INLINE.finditer(text):
        out.append(html.escape(text[pos:m.start()], quote=False))
        tok = m.group(0)
        if tok.startswith("`"):
            out.append(f"<code>{html.escape(tok[1:-1], quote=False)}</code>")
        elif tok.startswith("$"):
            out.append(html.escape(tok, quote=False))
        elif tok.startswith("**"):
            out.append(f"<strong>{inline(tok[2:-2])}</strong>")
        elif tok.startswith("*"):
            out.append(f"<em>{inline(tok[1:-1])}</em>")
        else:
            is_img = tok.startswith("!")
            label, href = re.match(r"!?\[([^\]]*)\]\(([^)\s]+)\)", tok).groups()
            if is_img:
                out.append(f'<img src="{html.escape(href)}" alt="{html.escape(label)}">')
            else:
                out.append(f'<a href="{html.escape(href)}">{inline(label)}</a>')
        pos = m.end()
    out.append(html.escape(text[pos:], quote=False))
    return "".join(out)


def _cells(line: str) -> list[str]:
    body = line.strip()
    if body.startswith("|"):
        body = body[1:]
    if body.endswith("|") and not body.endswith("\\|"):
        body = body[:-1]
    parts = re.split(r"(?<!\\)\|", body)
    return [p.strip().replace("\\|", "|") for p in parts]


def markdown_to_html(md: str, title: str = "Report") -> str:
    """A complete HTML5 document from the report's Markdown (see the module docstring)."""
    lines = md.splitlines()
    body: list[str] = []
    toc: list[tuple[int, str, str]] = []
    para: list[str] = []
    i = 0

    def flush():
        if para:
            body.append("<p>" + " ".join(inline(p) for p in para) + "</p>")
            para.clear()

    used = set()
    while i < len(lines):
        line = lines[i]
        s = line.strip()
        if not s:
            flush()
            i += 1
            continue
        h = re.match(r"^(#{1,6})\s+(.*)$", s)
        if h:
            flush()
            level, text = len(h.group(1)), h.group(2).strip()
            sid = slug(text)
            while sid in used:
                sid += "-x"
            used.add(sid)
            toc.append((level, sid, text))
            body.append(f'<h{level} id="{sid}">{inline(text)}</h{level}>')
            i += 1
            continue
        img = _IMAGE.match(s)
        if img:
            flush()
            alt, src = img.groups()
            body.append(f'<figure><img src="{html.escape(src)}" alt="{html.escape(alt)}"></figure>')
            i += 1
            continue
        if s.startswith("$$") and s.endswith("$$") and len(s) > 4:
            flush()
            body.append(f'<div class="math">{html.escape(s, quote=False)}</div>')
            i += 1
            continue
        if s.startswith("|"):
            flush()
            rows = []
            while i < len(lines) and lines[i].strip().startswith("|"):
                rows.append(_cells(lines[i]))
                i += 1
            head, rest = rows[0], rows[1:]
            if rest and all(re.fullmatch(r":?-{3,}:?", c) for c in rest[0]):
                rest = rest[1:]
            t = ["<table>", "<thead><tr>" + "".join(f"<th>{inline(c)}</th>" for c in head) + "</tr></thead>",
                 "<tbody>"]
            t += ["<tr>" + "".join(f"<td>{inline(c)}</td>" for c in r) + "</tr>" for r in rest]
            t += ["</tbody>", "</table>"]
            body.append("\n".join(t))
            continue
        if s.startswith("- "):
            flush()
            items = []
            while i < len(lines) and lines[i].strip().startswith("- "):
                items.append(lines[i].strip()[2:])
                i += 1
            body.append("<ul>" + "".join(f"<li>{inline(x)}</li>" for x in items) + "</ul>")
            continue
        para.append(s)
        i += 1
    flush()
    nav = ["<nav><strong>Contents</strong><ul>"]
    nav += [f'<li><a href="#{sid}">{inline(text)}</a></li>' for level, sid, text in toc if level == 2]
    nav += ["</ul></nav>"]
    return "\n".join([
        "<!DOCTYPE html>", '<html lang="en">', "<head>", '<meta charset="utf-8">',
        f"<title>{html.escape(title)}</title>", f"<style>{_CSS}</style>",
        "<script>window.MathJax = {tex: {inlineMath: [['$', '$']], displayMath: [['$$', '$$']]}};</script>",
        '<script async src="https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-chtml.js"></script>',
        "</head>", "<body>", *nav, *body, "</body>", "</html>", ""])
