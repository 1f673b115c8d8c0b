"""The report's HTML pages from its Markdown pages (pure text in, text out).

Markdown is parsed by markdown-it-py (CommonMark) with its plugins for pipe tables, footnotes,
heading anchors and dollar maths; every ``$...$`` and ``$$...$$`` is converted to MathML at build
time by latex2mathml, which browsers draw natively: the pages need no network and no script. A TeX
command the converter does not know raises :class:`MathError` (it would otherwise show as raw TeX).
Wide tables scroll inside their own box; a navigation bar across the pages and the page's contents
stand at the top. Links to a Markdown page of the set (``BENCHMARKS.md#x``) point to its HTML page.
"""
from __future__ import annotations

import html
import re
from dataclasses import dataclass
from functools import lru_cache

from latex2mathml.converter import convert
from markdown_it import MarkdownIt
from mdit_py_plugins.anchors import anchors_plugin
from mdit_py_plugins.dollarmath import dollarmath_plugin
from mdit_py_plugins.footnote import footnote_plugin

#: a TeX command left in the MathML: latex2mathml did not know it
_RAW_TEX = re.compile(r">[^<]*\\[A-Za-z]+[^<]*<")
_CSS = """
body { font-family: system-ui, sans-serif; max-width: 1100px; margin: 0 auto 3em; padding: 0 1em;
       line-height: 1.45; color: #222; }
nav.pages { position: sticky; top: 0; background: #1f3b5a; margin: 0 -1em 1em; padding: 0.5em 1em;
            z-index: 1; }
nav.pages a { color: #fff; margin-right: 1.4em; text-decoration: none; font-weight: 600; }
nav.pages a[aria-current] { text-decoration: underline; }
nav.contents { font-size: 0.9em; }
.table-wrap { overflow-x: auto; max-width: 100%; margin: 0.8em 0; }
table { border-collapse: collapse; font-size: 0.86em; }
th, td { border: 1px solid #bbb; padding: 0.25em 0.5em; vertical-align: top; }
th { background: #eef2f7; }
tr:nth-child(even) td { background: #fafafa; }
img { max-width: 100%; border: 1px solid #ddd; }
code { background: #f3f3f3; padding: 0 0.2em; }
math[display="block"] { overflow-x: auto; max-width: 100%; margin: 0.6em 0; }
blockquote { border: 1px solid #9ab; background: #f5f8fb; margin: 1em 0; padding: 0.1em 1em; }
"""


class MathError(ValueError):
    """A formula latex2mathml cannot convert (it would show as raw TeX)."""


@dataclass(frozen=True)
class Page:
    """One page of the report: its Markdown file, its HTML file and its name in the navigation bar."""
    md: str
    html: str
    title: str


def slug(text: str) -> str:
    """Anchor id of a heading.

    >>> slug("3. Fractionalization (Fig. 2)")
    '3-fractionalization-fig-2'
    """
    s = re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-")
    return s or "section"


def tex_to_mathml(tex: str, display: bool = False) -> str:
    """MathML of one formula (``display``: a block of its own).

    >>> "<msub><mi>&#x003B5;</mi><mi>y</mi></msub>" in tex_to_mathml(r"\\varepsilon_y")
    True
    >>> tex_to_mathml(r"\\notacommand x")
    Traceback (most recent call last):
    ...
    report.html.MathError: TeX not converted to MathML: '\\\\notacommand x'
    """
    try:
        out = convert(tex.strip(), display="block" if display else "inline")
    except Exception as exc:  # latex2mathml raises its own exception classes for bad TeX
        raise MathError(f"TeX not converted to MathML: {tex!r} ({exc})") from exc
    if _RAW_TEX.search(out):
        raise MathError(f"TeX not converted to MathML: {tex!r}")
    return out


def _math(content: str, opts: dict) -> str:
    return tex_to_mathml(content, bool(opts.get("display_mode")))


@lru_cache(maxsize=1)
def _parser() -> MarkdownIt:
    md = (MarkdownIt("commonmark", {"html": False, "typographer": False})
          .enable("table")
          .use(footnote_plugin)
          .use(anchors_plugin, min_level=1, max_level=4, slug_func=slug)
          .use(dollarmath_plugin, allow_labels=False, double_inline=True, renderer=_math))
    # $$...$$ inside a paragraph: the MathML block alone (a <div> may not stand in a <p>)
    md.add_render_rule("math_inline_double",
                       lambda self, tokens, idx, options, env: tex_to_mathml(tokens[idx].content, True))
    md.add_render_rule("table_open", lambda *a: '<div class="table-wrap"><table>\n')
    md.add_render_rule("table_close", lambda *a: "</table></div>\n")
    return md


def _page_links(body: str, pages) -> str:
    """``href="X.md"`` / ``"X.md#y"`` of a page of the set -> its HTML page."""
    names = {p.md: p.html for p in pages}

    def sub(m):
        target = names.get(m.group(1))
        return m.group(0) if target is None else f'href="{target}{m.group(2) or ""}"'
    return re.sub(r'href="([^"#]+\.md)(#[^"]*)?"', sub, body)


def _contents(parser, tokens, env) -> list[tuple[str, str]]:
    """(id, HTML of the text) of the page's level-2 headings."""
    render = parser.renderer.render
    return [(t.attrs.get("id", ""), render(tokens[k + 1].children, parser.options, env))
            for k, t in enumerate(tokens) if t.type == "heading_open" and t.tag == "h2"]


def _after_title(body: str, contents: str) -> list[str]:
    """The body with the contents after its first <h1> (or before the body without one)."""
    head, sep, rest = body.partition("</h1>")
    return [head + sep, contents, rest] if sep else [contents, body]


def markdown_to_html(md: str, title: str = "Report", pages=(), current: str | None = None) -> str:
    """A complete HTML5 document of one Markdown page. ``pages``: the :class:`Page` s of the
    navigation bar (``current``: this page's HTML name); links to their Markdown files are
    rewritten to their HTML files."""
    parser = _parser()
    env: dict = {}
    tokens = parser.parse(md, env)
    body = _page_links(parser.renderer.render(tokens, parser.options, env), pages)
    bar = ""
    if pages:
        here = ' aria-current="page"'
        links = [f'<a href="{p.html}"{here if p.html == current else ""}>{html.escape(p.title)}</a>'
                 for p in pages]
        bar = '<nav class="pages">' + "".join(links) + "</nav>"
    toc = _contents(parser, tokens, env)
    contents = ""
    if len(toc) > 1:
        items = "".join(f'<li><a href="#{sid}">{text}</a></li>' for sid, text in toc)
        contents = f'<nav class="contents"><strong>Contents</strong><ul>{items}</ul></nav>'
    return "\n".join([
        "<!DOCTYPE html>", '<html lang="en">', "<head>", '<meta charset="utf-8">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        f"<title>{html.escape(title)}</title>", f"<style>{_CSS}</style>", "</head>", "<body>",
        bar, *_after_title(body, contents), "</body>", "</html>", ""])


def render_pages(texts: dict[str, str], pages) -> dict[str, str]:
    """{HTML name: document} of every :class:`Page` whose Markdown name is in ``texts``
    ({Markdown name: text}); the navigation bar lists those pages."""
    present = tuple(p for p in pages if p.md in texts)
    return {p.html: markdown_to_html(texts[p.md], title=f"vacfrac: {p.title}", pages=present,
                                     current=p.html) for p in present}
