"""Tests of the browser check (tools/check_html.py) on small pages built here.

One clean page must pass at both widths; pages with the first draft's defects put back (an
equation wider than the column, an equation with no scroll box of its own, an output line too
long, inline code that pushes the page sideways, a figure with tiny text, a figure with no
text-size metadata, a figure kept wide on the phone without a scroll box, alt text that is the
file name, raw TeX, a MathJax error, MyST markup shown as text, a rich output's fallback text,
a link that lost its title, a console error, a network request, a missing image) must
fail, naming the page and the element, each defect on
its own (several share a page where the check is per element).

The browser tests need Debian's Chromium and Playwright (requirements-check.txt); without them
they are skipped, unless REQUIRE_BROWSER=1 (set by .ci/run), when they fail instead.
"""

import importlib.util
import json
import os
import shutil
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402

from companion.support import plotting  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
CHROMIUM = os.environ.get("CHROMIUM", "/usr/bin/chromium")


def _load(name, path):
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


check_html = _load("check_html", ROOT / "tools" / "check_html.py")
book_sphinx = _load("book_sphinx", ROOT / "_ext" / "book_sphinx.py")


def _browser_ready():
    if importlib.util.find_spec("playwright") is None:
        return "playwright is not installed (pip install -r requirements-check.txt)"
    if not Path(CHROMIUM).is_file():
        return f"no Chromium at {CHROMIUM} (apt-get install chromium)"
    return None


def need_browser():
    reason = _browser_ready()
    if reason:
        if os.environ.get("REQUIRE_BROWSER") == "1":
            pytest.fail(f"browser check required but {reason}")
        pytest.skip(reason)


# ------------------------------------------------------------------ pages

HEAD = """<!DOCTYPE html><html><head><meta charset="utf-8"><title>{title}</title>
<style>body {{ margin: 0; font: 16px sans-serif; }}
article {{ max-width: 672px; margin: 0 auto; }}
@media (max-width: 700px) {{ article {{ padding: 0 16px; }} }}
div.math {{ display: flex; flex-direction: row-reverse; gap: .5em; align-items: center; }}
div.math mjx-container {{ flex-grow: 1; }}
img {{ max-width: 100%; height: auto; }} figure {{ margin: 0; }}</style>
{css}
{mathjax}</head><body><article class="bd-article">
"""
# only the pages with TeX on them load MathJax (its start-up is most of a page load's cost)
MATHJAX = """<script>window.MathJax = {options: {processHtmlClass: "math"}};</script>
<script defer src="_static/mathjax/tex-mml-chtml.js"></script>
"""
TAIL = "</article></body></html>\n"
BOOK_CSS = '<link rel="stylesheet" href="_static/book.css">'
NO_SCROLL_CSS = "<style>div.math mjx-container { overflow: visible !important; }</style>"


def eq(tex, number):
    return (f'<div class="math notranslate nohighlight" id="equation-{number}">'
            f'<span class="eqno">({number})</span>\\[{tex}\\]</div>')


LONG_TEX = " + ".join(f"\\alpha_{{{i}}} \\beta_{{{i}}}" for i in range(40))
MEDIUM_TEX = " + ".join(f"x_{{{i}}}" for i in range(13))          # ~570 px: fits 1280, not 420


def figure(src, number, alt, width=None, cls=None):
    # MyST-NB writes the output's width metadata (100 CSS px per inch) as the image's width and
    # links the image to its file; the book's extension adds the phone-width class
    style = f' style="width: {width}px;"' if width else ""
    klass = f' class="{cls}"' if cls else ""
    return (f'<figure><a class="reference internal image-reference" href="{src}">'
            f'<img src="{src}" alt="{alt}"{klass}{style}></a><figcaption><p>'
            f'<span class="caption-number">Fig. {number} </span>A figure.</p></figcaption></figure>')


def page(title, body, css=BOOK_CSS, math=False):
    return HEAD.format(title=title, css=css, mathjax=MATHJAX if math else "") + body + TAIL


def save_png(path, fig, *, metadata=True, dpi=plotting.SAVE_DPI):
    if metadata:
        data, _ = plotting.figure_png(fig, dpi=dpi)
        path.write_bytes(data)
    else:
        fig.savefig(path, dpi=dpi, bbox_inches="tight")
    plt.close(fig)


def make_site(root, pages, figures):
    static = root / "_static"
    static.mkdir(parents=True)
    vendor = _load("vendor_mathjax", ROOT / "tools" / "vendor_mathjax.py")
    vendor.main(str(static / "mathjax"))
    shutil.copy(ROOT / "_ext" / "static" / "book.css", static / "book.css")
    for name, make in figures.items():
        make(root / name)
    for name, html in pages.items():
        (root / name).write_text(html, encoding="utf-8")
    (root / "index.html").write_text(page("index", "<p>Index.</p>"), encoding="utf-8")


def good_png():
    with plotting.book_style():
        fig, axes = plotting.subplots(2)
        axes[0].plot([0, 1], [0, 1], label=r"$\mu_E$")
        axes[0].legend()
        axes[1].set_xlabel(r"$\beta$")
        data, _ = plotting.figure_png(fig)
        plt.close(fig)
    return data


GOOD_PNG = good_png()
GOOD_PHONE = book_sphinx.phone_width_class(GOOD_PNG)    # as _ext/book_sphinx.py classes it


def good_figure(path):
    path.write_bytes(GOOD_PNG)


def tiny_figure(path):
    # the first draft's figures: 11 in wide, 8 pt ticks, shown in the 672 px column
    fig, ax = plt.subplots(figsize=(11, 4))
    ax.plot([0, 1])
    ax.tick_params(labelsize=8)
    ax.set_xlabel("horizon", fontsize=8)
    save_png(path, fig, dpi=100)


def unknown_figure(path):
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot([0, 1])
    save_png(path, fig, metadata=False, dpi=100)


CLEAN = page("clean", "\n".join([
    "<h1>A clean page</h1>",
    r'<p>Inline math <span class="math notranslate nohighlight">\(\pi_E(a \mid s)\)</span> and the '
    "name <code class=\"docutils literal notranslate\"><span class=\"pre\">"
    "companion.methods.apprenticeship.projection_iteration_bound_for_the_long_names</span></code> "
    "wraps on a phone.</p>",
    eq(r"G(\pi) = \sum_{t=0}^{T-1} \gamma^t r(s_t, a_t)", 1),
    eq(MEDIUM_TEX, 2),
    # a printed line of 88 characters fits the desktop column at book.css's output size
    '<div class="cell_output docutils container"><pre>success rate 0.91 over 25 starts\n'
    + "x" * 88 + "</pre></div>",
    figure("good.png", 1, "Two panels: a rising line labelled mu_E, and an empty panel.", width=683,
           cls=GOOD_PHONE),
    # MyST syntax where it is meant: a code cell's source and an inline code literal
    '<div class="cell"><div class="cell_input"><pre>print("```{note} in a string")</pre></div></div>',
    '<p>Write <code class="docutils literal notranslate">{term}`coupling`</code> for a glossary link; '
    'see <a class="reference internal" href="index.html#ex-1"><span>The drift lemma</span></a>.</p>',
    # a numbered reference in a sentence is meant; only an index entry must show its title
    '<p>As <a class="reference internal" href="index.html#ex-6"><span class="std std-numref">'
    "Exercise 6</span></a> shows.</p>",
    '<ul><li><a class="reference internal" href="index.html#ex-2"><span>Swap the classifier</span>'
    "</a></li></ul>",
]), math=True)

# Where a check is per element (equations, outputs, figures, TeX), several defects share a page;
# what is per page (sideways scrolling, console, network, the no-scroll-box style) has its own.
DEFECTS = {
    "math.html": page("math", "\n".join([
        eq(LONG_TEX, 7),
        # MathJax runs here but leaves $...$ alone (not one of its delimiters, as in the book)
        r"<p>The rate $\eta$ was left as typed in a caption.</p>",
        r'<p><span class="math notranslate nohighlight">\(\frac{1}\)</span></p>',
    ]), math=True),
    "no_scroll_box.html": page("noscroll", eq(MEDIUM_TEX, 8), css=NO_SCROLL_CSS, math=True),
    # kept readable on the phone, but the link around it no longer scrolls: cut off
    "no_scroll_figure.html": page("noscrollfig", figure(
        "good.png", 2, "Two panels: a rising line labelled mu_E, and an empty panel.", width=683,
        cls=GOOD_PHONE), css=BOOK_CSS + "<style>figure > a.image-reference "
                                        "{ overflow: hidden !important; }</style>"),
    "figures.html": page("figures", "\n".join([
        '<div class="cell"><div class="cell_output docutils container">'
        "<pre>IRLS iterations per model: " + "[6, 6, 6, 17]  " * 12 + "ranks</pre></div></div>",
        figure("tiny.png", 3, "A line against the horizon."),
        figure("unknown.png", 4, "A line."),
        figure("good.png", 5, "good.png"),
        figure("not_there.png", 6, "A figure that is not there."),
    ])),
    "inline_code.html": page("code", "<p>See <code class=\"docutils literal notranslate\">"
                             "<span class=\"pre\">"
                             "companion.methods.apprenticeship.projection_iteration_bound_and_more_words"
                             "</span></code>.</p>",
                             css="<style>span.pre { white-space: nowrap; }</style>"),
    "console_error.html": page("console", "<script>const THEBE_JS_URL = 1;</script>"
                               "<script>const THEBE_JS_URL = 2;</script><p>Twice.</p>"),

    # the second review's rendering defects (issue 20), each on its own page
    "raw_markup.html": page("markup", "\n".join([
        "<p>```{prf:algorithm} Reading a Gymnasium transition table (<code class=\"docutils literal "
        "notranslate\"><span class=\"pre\">from_gymnasium</span></code>)</p>",
    ])),
    "repr_fallback.html": page("repr", '<div class="cell"><div class="cell_output docutils container">'
                               "<div><pre>BehaviouralCloning(classifier=...)</pre><b>In a Jupyter "
                               "environment, please rerun this cell to show the HTML representation "
                               "or trust the notebook.</b></div></div></div>"),
    "untitled_link.html": page("untitled", '<table><tr><td><p><a class="reference internal" '
                               'href="maxent_irl.html#ex-maxent_irl-3"><span class="std std-numref">'
                               "Exercise 27</span></a></p></td></tr></table>"),
    "network.html": page("network", '<p>A font from a CDN.</p>'
                         '<img src="https://cdn.example.invalid/x.png" alt="remote">'),
}


def report_from_json(path):
    """The :class:`Report` that ``main`` wrote as JSON (``--json``): its results, and their
    failures in the order they were found."""
    results = []
    for r in json.loads(Path(path).read_text()):
        r["failures"] = [check_html.Failure(**f) for f in r["failures"]]
        results.append(check_html.PageResult(**r))
    return check_html.Report(results, [f for r in results for f in r.failures])


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    """One site holding the clean page and every defect page, checked in one browser session
    through the command line (``main``), whose exit status, report file and JSON the tests read
    (the MathJax copy and the browser start-up are the fixtures' main cost)."""
    need_browser()
    root = tmp_path_factory.mktemp("site")
    make_site(root, {"clean.html": CLEAN, **DEFECTS},
              {"good.png": good_figure, "tiny.png": tiny_figure, "unknown.png": unknown_figure})
    out = tmp_path_factory.mktemp("out")
    code = check_html.main([str(root), "--pages", ",".join(["clean.html"] + sorted(DEFECTS)),
                            "--widths", "1280,420", "--report", str(out / "report.txt"),
                            "--json", str(out / "report.json")])
    return root, report_from_json(out / "report.json"), code, out / "report.txt"


def only(report, names):
    """The part of ``report`` about the pages ``names`` (without ".html")."""
    return check_html.Report([r for r in report.results if r.page in names],
                             [f for f in report.failures if f.page in names])


@pytest.fixture(scope="module")
def clean_report(site):
    root, report, _, _ = site
    report = only(report, {"clean"})
    report.natural_width = int.from_bytes((root / "good.png").read_bytes()[16:20], "big")
    return report


@pytest.fixture(scope="module")
def defect_report(site):
    root, report, _, _ = site
    report = only(report, {name[:-5] for name in DEFECTS})
    report.tiny_natural_width = int.from_bytes((root / "tiny.png").read_bytes()[16:20], "big")
    return report


def failures(report, page, kind, width=None):
    return [f for f in report.failures if f.page == page and f.kind == kind
            and (width is None or f.width == width)]


# ------------------------------------------------------------------ the clean page

def test_clean_page_passes_at_both_widths(clean_report):
    assert clean_report.failures == [], clean_report.text()
    by_width = {r.width: r for r in clean_report.results}
    assert set(by_width) == {1280, 420}
    desktop, phone = by_width[1280], by_width[420]
    assert desktop.n_equations == phone.n_equations == 2
    assert desktop.n_images == 1 and desktop.n_outputs == 1
    assert desktop.widest_output["chars"] == 88
    # the medium equation fits the desktop column and scrolls in its own box on the phone
    assert desktop.widest_equation["content"] <= desktop.widest_equation["box"] + 1
    assert phone.widest_equation["content"] > phone.widest_equation["box"]
    assert phone.widest_equation["scrolls"]
    # the styled figure's 9 pt text at 150 dpi, its 683 px display width capped by the
    # 672 px column: 9 * 150 / 72 * 672 / natural width, about 12.3 CSS px
    expected = 9 * plotting.SAVE_DPI / 72 * 672 / clean_report.natural_width
    assert desktop.smallest_text["px"] == pytest.approx(expected, rel=0.01)
    assert desktop.smallest_text["px"] > 12
    assert not desktop.smallest_text["estimated"]
    # on the phone the figure keeps the width its class gives (a multiple of 20 px at which
    # its text shows at least 9 px), wider than the column, and scrolls in its own box
    assert 9.0 <= phone.smallest_text["px"] < 9.0 * (1 + 20 / 400)
    assert "0 failure(s)" in clean_report.text()


# ------------------------------------------------------------------ each defect

def element(fs, prefix):
    return [f for f in fs if f.element.startswith(prefix)]


def test_equation_wider_than_the_desktop_column_fails(defect_report):
    f = failures(defect_report, "math", "equation", 1280)
    assert len(f) == 1 and f[0].element.startswith("equation (7)")
    assert "break it over lines" in f[0].detail
    # on the phone it scrolls inside its own box (book.css): no failure there
    assert failures(defect_report, "math", "equation", 420) == []
    assert failures(defect_report, "math", "sideways") == []


def test_equation_without_a_scroll_box_fails_on_the_phone(defect_report):
    assert failures(defect_report, "no_scroll_box", "equation", 1280) == []
    f = failures(defect_report, "no_scroll_box", "equation", 420)
    assert len(f) == 1 and f[0].element.startswith("equation (8)")
    assert "no scroll box" in f[0].detail
    # (centred, it spills out on the left, where no scroll reaches: the page itself does not
    # scroll sideways, the equation is just cut off)


def test_long_output_line_fails(defect_report):
    f = failures(defect_report, "figures", "output", 1280)
    assert len(f) == 1
    assert f[0].element.startswith('output of cell 1 "IRLS iterations per model')
    assert "characters on its longest line" in f[0].detail


def test_unbreakable_inline_code_scrolls_the_phone_page_sideways(defect_report):
    f = failures(defect_report, "inline_code", "sideways", 420)
    assert len(f) == 1 and "projection_iteration_bound" in f[0].detail
    assert failures(defect_report, "inline_code", "sideways", 1280) == []


def test_tiny_figure_text_fails_with_its_displayed_size(defect_report):
    # the tiny and the metadata-less figure fail on text size; the styled one (Fig. 5) does not
    assert sorted(f.element[:6] for f in failures(defect_report, "figures", "image-text", 1280)) \
        == ["Fig. 3", "Fig. 4"]
    f = element(failures(defect_report, "figures", "image-text", 1280), "Fig. 3")
    assert len(f) == 1
    shown = float(f[0].detail.split("shown ")[1].split(" px")[0])
    # 8 pt at 100 dpi in an image about 9 in wide once cropped, shown in the 672 px column
    natural = defect_report.tiny_natural_width
    assert natural > 672
    assert shown == pytest.approx(8 * 100 / 72 * 672 / natural, abs=0.05)
    assert shown < 9
    # on the phone (no phone-width class) it shrinks further and fails there too
    phone = [r for r in defect_report.results if r.page == "figures" and r.width == 420][0]
    assert phone.smallest_text["label"].startswith("Fig. 3")
    assert phone.smallest_text["px"] < shown
    assert element(failures(defect_report, "figures", "image-text", 420), "Fig. 3")


def test_figure_kept_wide_on_the_phone_needs_its_scroll_box(defect_report):
    assert failures(defect_report, "no_scroll_figure", "image-width", 1280) == []
    f = failures(defect_report, "no_scroll_figure", "image-width", 420)
    assert len(f) == 1 and f[0].element.startswith("Fig. 2")
    assert "no scroll box" in f[0].detail
    # its text is readable: the failure is the cut-off figure, not the text size
    assert failures(defect_report, "no_scroll_figure", "image-text") == []


def test_figure_without_metadata_is_reported_unknown(defect_report):
    f = element(failures(defect_report, "figures", "image-text", 1280), "Fig. 4")
    assert len(f) == 1
    assert "no text-size metadata" in f[0].detail


def test_alt_text_equal_to_the_file_name_fails_once(defect_report):
    # only Fig. 5's alt text is its file name; the others say what they show
    f = failures(defect_report, "figures", "alt-text")
    assert len(f) == 1 and f[0].width == 1280 and f[0].element.startswith("Fig. 5")


def test_raw_tex_fails(defect_report):
    # the typeset display equation and the inline math (even the one in error) are not raw TeX
    f = failures(defect_report, "math", "raw-tex")
    assert f and all("$\\eta$" in x.detail for x in f)


def test_mathjax_error_fails(defect_report):
    f = failures(defect_report, "math", "mathjax-error", 1280)
    assert len(f) == 1 and "frac" in f[0].element + f[0].detail


def test_myst_markup_shown_as_text_fails_once(defect_report):
    f = failures(defect_report, "raw_markup", "raw-markup")
    assert len(f) == 1 and f[0].width == 1280
    assert "{prf:algorithm}" in f[0].detail and "Reading a Gymnasium" in f[0].element


def test_a_role_left_as_typed_is_markup_too():
    assert check_html  # the pattern is the page script's; check it on the strings it must catch
    import re
    js = re.search(r"const markupPattern = /(.*)/;", check_html.MEASURE_JS).group(1)
    pattern = re.compile(js.replace("\\/", "/"))
    for text in ["See {doc}`intro` first", "{glue:text}`gw_s0:.3f` of the cells",
                 "::::{dropdown} Folded", "```{exercise} Title"]:
        assert pattern.search(text), text
    for text in ["a set {1, 2}", "the dict {'a': 1}", "f(x) = `x`"]:
        assert not pattern.search(text), text


def test_a_rich_output_printed_as_its_fallback_text_fails(defect_report):
    f = failures(defect_report, "repr_fallback", "repr-fallback")
    assert len(f) == 1 and f[0].width == 1280 and f[0].element == "output of cell 1"
    assert "rerun this cell" in f[0].detail


def test_a_link_that_lost_its_title_fails(defect_report):
    f = failures(defect_report, "untitled_link", "untitled-link")
    assert len(f) == 1 and f[0].width == 1280
    assert "ex-maxent_irl-3" in f[0].element and "Exercise 27" in f[0].detail


def test_console_error_fails(defect_report):
    f = failures(defect_report, "console_error", "console", 1280)
    assert len(f) == 1 and "THEBE_JS_URL" in f[0].detail and "already been declared" in f[0].detail


def test_a_late_console_message_is_the_page_that_logged_it():
    # The browser's events reach Python during the next call into it. A message a page logs
    # after it was measured arrives during the next navigation: the check first leaves the
    # page (about:blank), so the message lands before the page's events are read.
    class Page:
        def __init__(self, events):
            self.events, self.urls = events, []

        def goto(self, url, **kwargs):
            self.urls.append(url)
            if url == "about:blank":
                self.events.append(("console", "console.error", "logged after measuring"))

        def evaluate(self, js, *args):
            return {"vw": 1280, "scrollWidth": 1280, "equations": [], "outputs": [],
                    "images": [], "rawtex": [], "merrors": [], "sideways": [], "rawmarkup": [],
                    "reprs": [], "untitled": []}

    events = []
    browser_page = Page(events)
    args = check_html.argparse.Namespace(timeout=5, min_text_px=9.0, allow_unknown_images=False,
                                         widths=(1280,))
    first, second = check_html.PageResult("first", 1280), check_html.PageResult("second", 1280)
    for name, result in (("first", first), ("second", second)):
        check_html._check_page(browser_page, f"http://x/{name}.html", name, 1280, ".", "http://x/",
                               args, result, events)
    assert browser_page.urls == ["http://x/first.html", "about:blank",
                                 "http://x/second.html", "about:blank"]
    assert [f.detail for f in first.failures] == ["logged after measuring"]
    assert [f.page for f in second.failures] == ["second"]      # its own, and only that


def test_request_leaving_the_machine_is_blocked_and_fails(defect_report):
    f = failures(defect_report, "network", "network", 1280)
    assert [x.element for x in f] == ["https://cdn.example.invalid/x.png"]
    assert "blocked" in f[0].detail


def test_missing_image_fails(defect_report):
    f = failures(defect_report, "figures", "image", 1280)
    assert any(x.element.startswith("Fig. 6") and x.detail == "failed to load" for x in f)
    # only the missing one: the figures that are there loaded
    assert all("not_there.png" in x.element for x in f)


def test_every_defect_page_fails_and_the_report_names_it(defect_report):
    failed = {f.page for f in defect_report.failures}
    assert failed == {name[:-5] for name in DEFECTS}
    text = defect_report.text()
    for name in DEFECTS:
        assert f"FAIL {name[:-5]} @" in text


def test_main_exit_status_and_report_file(site, tmp_path):
    _, report, code, report_file = site
    # the site's check ran through main: exit status 1 for the failures, the report file is the
    # report the JSON measurements give (every page at both widths, in the order asked for)
    assert code == 1
    text = report_file.read_text()
    assert text == report.text() and "[raw-tex]" in text
    pages = ["clean"] + sorted(name[:-5] for name in DEFECTS)
    assert [(r.page, r.width) for r in report.results] == [(p, w) for w in (1280, 420) for p in pages]
    assert check_html.main([str(tmp_path / "nowhere")]) == 2


# ------------------------------------------------------------------ no browser needed

def test_png_text_and_displayed_size_arithmetic(tmp_path):
    fig, ax = plt.subplots(figsize=(6.72, 3))
    ax.plot([0, 1])
    ax.tick_params(labelsize=9)
    data, info = plotting.figure_png(fig, dpi=150)
    plt.close(fig)
    meta = check_html.png_text(data)
    assert float(meta["companion.min_font_pt"]) == 9.0 and meta["companion.dpi"] == "150"
    # shown at 100 CSS px per inch: 9 pt -> 12.5 px
    px, estimated = check_html.image_text_px(data, info["width_px"], info["width_px"] * 100 / 150)
    assert not estimated and px == pytest.approx(12.5)
    # no metadata: matplotlib's defaults, flagged as an estimate
    px, estimated = check_html.image_text_px(b"GIF89a", 1100, 672)
    assert estimated and px == pytest.approx(10 * 100 / 72 * 672 / 1100)
    assert check_html.png_text(b"not a png") == {}


def test_bad_widths_are_rejected():
    with pytest.raises(SystemExit):
        check_html.main(["--widths", "wide"])
