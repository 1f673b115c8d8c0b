"""The report's HTML pages (report.html over markdown-it-py): formulas come out as MathML with no
TeX or dollar sign left, tables scroll in their own box, the navigation bar joins the pages, every
figure and every link of every page resolves, and the markup is well-formed. Built pages come from
the session's quick report (tests/report/conftest.py)."""
import re
from html.parser import HTMLParser
from pathlib import Path

import pytest

from report.build import PAGES, TIMING_FILES
from report.html import MathError, Page, markdown_to_html, render_pages, tex_to_mathml
from report.paths import OUT_DIR
from report.screenshots import BROWSERS
from report.screenshots import main as screenshots_main

#: the TeX of the report's formulas that are hardest to convert (the theory section's and the
#: definitions'): each must become MathML with its fraction, root, sub- and superscripts
REPORT_TEX = (r"\varepsilon_y = (H_0 - H)/H_0", r"H_0 = 2R + (n - 1)\sqrt{3} R",
              r"\sigma_{xx}/\sigma_{yy} = 1/(3(1-\varepsilon)^2) \to 1/3",
              r"|\tau| = \frac{\sqrt{3}}{4}(C_{yyyy} - C_{xxyy})|e_{yy}|",
              r"\sigma = \left[\begin{matrix}- P \nu & 0\\0 & - P\end{matrix}\right]",
              r"\phi(r, \theta) = \left(- \frac{P_{1}}{4}\right) \log{\left(r \right)} \cos{\left(2 \theta \right)}",
              r"\sigma_{yy}^\mathrm{far}", r"k \propto \delta^{1/2}", r"r/a \approx")


class Page_(HTMLParser):
    """Tags nest, ids, hrefs and srcs, and the text outside <code> of one HTML page."""
    VOID = {"meta", "img", "br", "hr", "link", "input"}

    def __init__(self, text: str):
        super().__init__()
        self.stack, self.errors, self.ids, self.hrefs, self.srcs, self.text = [], [], set(), [], [], []
        self.code = 0
        self.feed(text)
        self.close()

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if "id" in a:
            self.ids.add(a["id"])
        if tag == "a" and "href" in a:
            self.hrefs.append(a["href"])
        if tag == "img":
            self.srcs.append(a.get("src"))
        self.code += tag in ("code", "style")
        if tag not in self.VOID:
            self.stack.append(tag)

    def handle_endtag(self, tag):
        if tag in self.VOID:
            return
        self.code -= tag in ("code", "style")
        if not self.stack or self.stack[-1] != tag:
            self.errors.append(f"</{tag}> closes {self.stack[-1:]}")
        else:
            self.stack.pop()

    def handle_data(self, data):
        if not self.code:
            self.text.append(data)


def _pages(out: Path) -> dict[str, Page_]:
    return {p.name: Page_(p.read_text()) for p in sorted(out.glob("*.html"))}


def test_tex_becomes_mathml():
    """Each of the report's hard formulas converts; fractions, roots, sub/superscripts and Greek
    letters are MathML elements; a TeX command the converter does not know is an error, not raw TeX."""
    for tex in REPORT_TEX:
        m = tex_to_mathml(tex)
        assert m.startswith("<math") and "\\" not in m, tex
    m = tex_to_mathml(r"\frac{\sqrt{3}}{8\pi} \varepsilon_y^2", display=True)
    for tag in ("<mfrac>", "<msqrt>", "<msubsup>", 'display="block"'):
        assert tag in m, tag
    assert "&#x003B5;" in m and "&#x003C0;" in m  # epsilon, pi
    with pytest.raises(MathError, match="notacommand"):
        tex_to_mathml(r"\notacommand x")


def test_markdown_page_tables_footnotes_maths_and_escapes():
    """A page with a table, a footnote, inline and display maths, markup characters and a link to
    another page of the set: MathML, no dollar sign, the table in a scrolling box, escaped text,
    the link rewritten to the HTML page, the navigation bar marking the current page."""
    md = ("# T\n\nSee [the benchmarks](BENCHMARKS.md#speed) and [run times](TIMING.md).[^1]\n\n"
          "## A $\\varepsilon_y$\n\n| a | b |\n|---|---|\n| x < y & z | `i<j` $m/(m-1)$ |\n\n"
          "$$ \\tau_P = \\frac{K b}{8\\pi h} $$\n\n- one *two*\n- three\n\n## B\n\n[^1]: a note.\n")
    pages = (Page("REPORT.md", "index.html", "Report"), Page("BENCHMARKS.md", "benchmarks.html", "Bench"))
    h = markdown_to_html(md, pages=pages, current="index.html")
    p = Page_(h)
    assert p.errors == [] and p.stack == []
    assert "$" not in h and h.count("<math") == 4  # the heading's twice: contents and heading
    assert '<div class="table-wrap"><table>' in h
    assert "x &lt; y &amp; z" in h and "<code>i&lt;j</code>" in h
    assert 'href="benchmarks.html#speed"' in h and 'href="TIMING.md"' in h
    assert '<a href="index.html" aria-current="page">Report</a>' in h
    assert 'class="footnote' in h and "a note." in h
    assert "<em>two</em>" in h
    assert h.index("</h1>") < h.index('<nav class="contents">') < h.index('<h2 id="a')
    docs = render_pages({"REPORT.md": md}, pages)
    assert list(docs) == ["index.html"] and 'href="benchmarks.html"' not in docs["index.html"]


def _no_raw_tex(out: Path) -> int:
    """Assert no page of ``out`` has a dollar sign or a TeX command in its text (outside code);
    the number of MathML formulas."""
    pages = _pages(out)
    assert {p.html for p in PAGES if (out / p.md).is_file()} == set(pages)
    assert "index.html" in pages
    n_math = 0
    for name, p in pages.items():
        text = "".join(p.text)
        assert "$" not in text, (name, text[max(0, text.find("$") - 60):text.find("$") + 60])
        assert not re.search(r"\\[A-Za-z]+", text), (name, re.search(r".{0,40}\\[A-Za-z]+.{0,40}", text))
        n_math += (out / name).read_text().count("<math")
    return n_math


def _links_resolve(out: Path, unwritten=()) -> dict:
    """Assert every page of ``out`` nests its tags, links every other page, and every image and
    link resolves (a file in ``out``, an id on its page, no network; ``unwritten``: files a build
    writes that ``out`` may lack); the pages."""
    pages = _pages(out)
    for name, p in pages.items():
        assert p.errors == [] and p.stack == [], name
        for other in pages:
            assert other in p.hrefs, (name, other)
        for src in p.srcs:
            assert (out / src).is_file(), (name, src)
        for href in p.hrefs:
            assert not re.match(r"[a-z]+:", href), (name, href)
            target, _, frag = href.partition("#")
            doc = p if not target else pages.get(target)
            if target and target not in unwritten:
                assert (out / target).is_file(), (name, href)
            if frag and doc is not None:
                assert frag in doc.ids, (name, href)
    return pages


def test_built_pages_have_no_raw_tex(built):
    """No page of the built report has a dollar sign or a TeX command in its text (outside code):
    every formula became MathML."""
    assert _no_raw_tex(built[0]) >= 20


def test_built_pages_well_formed_and_every_link_resolves(built):
    """Every page nests its tags, carries the navigation bar to every other page, and every image
    and every link resolves: a file in the report folder, an id on its page, no network."""
    pages = _links_resolve(built[0])
    assert len(pages["index.html"].srcs) >= 7


def test_committed_pages_too():
    """The same checks on the committed report (report/out), as a reader of the repository sees it
    (the run-time files, TIMING.md and timing.json, are written by a build, not committed)."""
    assert _no_raw_tex(OUT_DIR) >= 20
    assert len(_links_resolve(OUT_DIR, unwritten=TIMING_FILES)["index.html"].srcs) >= 7


def test_screenshots_say_when_chromium_is_missing(built, tmp_path, monkeypatch, capsys):
    """Without a Chromium on PATH the screenshot command says which names it looked for and exits 2,
    having written nothing."""
    monkeypatch.setenv("PATH", str(tmp_path / "empty"))
    shots = tmp_path / "shots"
    assert screenshots_main([str(built[0]), str(shots)]) == 2
    err = capsys.readouterr().err
    assert "no headless Chromium" in err and all(b in err for b in BROWSERS)
    assert not shots.exists()
    assert screenshots_main([str(tmp_path), str(shots)]) == 2
    assert "no *.html" in capsys.readouterr().err
