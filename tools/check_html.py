"""Open every page of the built book in headless Chromium and check what a reader sees.

Usage::

    python tools/check_html.py [BUILD_DIR] [--report FILE] [--screenshots DIR]
                               [--widths 1280,420] [--allow-unknown-images]

BUILD_DIR defaults to ``_build/html`` (``make book``). Every page is served from a loopback HTTP
server and opened at each width (1280 px, a desktop, and 420 px, a phone). The check fails,
naming the page and the element, when

* a display equation is wider than its box: at desktop width always (long equations must be
  broken over lines), at phone width only when it is not inside its own scroll box;
* a printed output block is wider than its box, with the same two rules;
* the page scrolls sideways;
* an image fails to load, or its smallest text is shown smaller than ``--min-text-px`` (9 CSS
  px), at either width. The smallest text comes from the PNG's ``tEXt`` chunks written by
  ``companion.support.plotting`` (``companion.min_font_pt``, ``companion.dpi``): ``pt * dpi / 72``
  image pixels, times displayed width over natural width. An image without them fails too
  ("unknown"; ``--allow-unknown-images`` only reports it), with an estimate under matplotlib's
  defaults (10 pt text at 100 dpi) for orientation. On a phone the book keeps each figure at
  least as wide as that size needs (``phone-w-N`` classes, ``_ext/book_sphinx.py``), so it is
  wider than the column there;
* an image is wider than its box: at desktop width always, at phone width only when the box
  does not scroll sideways;
* MathJax left TeX untypeset (a ``.math`` element with no typeset output, or TeX delimiters
  such as ``\\(``, ``$$`` or ``$...\\cmd...$`` in the page's text outside code) or reported
  an error (``mjx-merror``);
* an image's alt text is empty or is its file name;
* MyST markup is shown as text: a directive fence (```` ```{prf:algorithm} ````) or a role
  (``{doc}`x` ``) in prose, a literal block or an output; code cells' source and inline code
  are exempt ("raw-markup");
* a cell's output is a rich object's fallback text: an estimator's "In a Jupyter environment,
  please rerun this cell to show the HTML representation", ``<... object at 0x...>``,
  ``<Figure size ... with N Axes>`` ("repr-fallback");
* an index entry (a link that is the whole of its table cell or list item) shows a bare
  "Exercise 27" (or Solution, Algorithm, Theorem, Lemma, Definition and a number) instead of
  its title, as a link does whose title Sphinx could not use ("untitled-link"; in a sentence a
  numbered reference is meant);
* the browser console logs an error, or a script throws (until the page is left: each page
  is followed by about:blank, so a late message is charged to the page that logged it);
* any request goes anywhere but the loopback server (it is blocked and reported).

The report gives, per page and width, the widest display equation and output block against
their boxes and the smallest figure text as displayed, then every failure. Exit status 1 when
anything failed, 2 when the check could not run.

Chromium is Debian's ``/usr/bin/chromium`` (``--chromium`` or ``$CHROMIUM`` to change), driven
by Playwright for Python (``requirements-check.txt``); Playwright's own browser download is
never used.
"""

from __future__ import annotations

import argparse
import dataclasses
import http.server
import json
import os
import sys
import tempfile
import threading
from pathlib import Path
from urllib.parse import unquote, urlparse

from companion.support.plotting import read_png_text

DESKTOP, PHONE = 1280, 420
MIN_TEXT_PX = 9.0
FALLBACK_FONT_PT, FALLBACK_DPI = 10.0, 100.0        # matplotlib's defaults, for images without metadata
PNG_KEY_FONT, PNG_KEY_DPI = "companion.min_font_pt", "companion.dpi"
CHROMIUM_ARGS = [
    "--no-sandbox", "--disable-gpu", "--disable-background-networking",
    "--disable-component-update", "--disable-sync", "--no-first-run", "--disable-quic",
    "--disable-dev-shm-usage", "--dns-prefetch-disable", "--disable-domain-reliability",
    "--disable-features=OptimizationHints,MediaRouter,Translate,AutofillServerCommunication",
    "--no-pings", "--metrics-recording-only", "--hide-scrollbars",
]
SKIP_DIRS = {"_static", "_sources", "_images"}


@dataclasses.dataclass
class Failure:
    page: str
    width: int
    kind: str           # equation, output, sideways, image, image-text, alt-text, raw-tex, mathjax-error,
                        # raw-markup, repr-fallback, untitled-link, console, network, load
    element: str
    detail: str

    def __str__(self):
        return f"FAIL {self.page} @{self.width}px [{self.kind}] {self.element}: {self.detail}"


@dataclasses.dataclass
class PageResult:
    page: str
    width: int
    widest_equation: dict | None = None
    widest_output: dict | None = None
    smallest_text: dict | None = None
    n_equations: int = 0
    n_outputs: int = 0
    n_images: int = 0
    failures: list = dataclasses.field(default_factory=list)


@dataclasses.dataclass
class Report:
    results: list
    failures: list

    @property
    def ok(self):
        return not self.failures

    def kinds(self):
        return {(f.page, f.width, f.kind) for f in self.failures}

    def text(self):
        lines = ["Browser check of the built book", ""]
        pages = sorted({r.page for r in self.results})
        for page in pages:
            lines.append(f"== {page}")
            for r in sorted((r for r in self.results if r.page == page), key=lambda r: -r.width):
                eq, out, img = r.widest_equation, r.widest_output, r.smallest_text
                eq_s = (f"{eq['content']:.0f}/{eq['box']:.0f} px ({eq['label']})" if eq else "none")
                out_s = (f"{out['content']:.0f}/{out['box']:.0f} px, {out['chars']} chars ({out['label']})"
                         if out else "none")
                if img:
                    est = " (unknown: estimate)" if img.get("estimated") else ""
                    img_s = f"{img['px']:.1f} px{est} ({img['label']})"
                else:
                    img_s = "no figures"
                lines.append(f"  @{r.width:>4}px  equations {r.n_equations:>3}, widest {eq_s}")
                lines.append(f"           outputs {r.n_outputs:>3}, widest {out_s}")
                lines.append(f"           images {r.n_images:>3}, smallest text {img_s}")
                lines.append(f"           failures {len(r.failures)}")
        lines.append("")
        lines.append(f"{len(self.failures)} failure(s)")
        lines.extend(str(f) for f in self.failures)
        return "\n".join(lines) + "\n"


# ------------------------------------------------------------------------------------- images

def png_text(data):
    """The tEXt chunks of PNG bytes (empty dict for anything else), read by the same function
    that the figure style's writer is tested against."""
    try:
        return read_png_text(data)
    except ValueError:
        return {}


def image_text_px(data, natural_width, shown_width):
    """(smallest text in CSS px as shown, estimated?) for an image's bytes and sizes."""
    meta = png_text(data)
    estimated = PNG_KEY_FONT not in meta
    pt = FALLBACK_FONT_PT if estimated else float(meta[PNG_KEY_FONT])
    dpi = float(meta.get(PNG_KEY_DPI, FALLBACK_DPI)) if not estimated else FALLBACK_DPI
    if natural_width <= 0:
        return None, estimated
    return pt * dpi / 72 * shown_width / natural_width, estimated


# ------------------------------------------------------------------------------ page script

MEASURE_JS = r"""
() => {
  const vw = document.documentElement.clientWidth;
  const out = {vw, scrollWidth: document.documentElement.scrollWidth, equations: [], outputs: [],
               images: [], rawtex: [], merrors: [], sideways: []};
  const describe = (el) => {
    let s = el.tagName.toLowerCase();
    if (el.id) s += '#' + el.id;
    if (el.classList.length) s += '.' + [...el.classList].slice(0, 2).join('.');
    const t = (el.textContent || '').replace(/\s+/g, ' ').trim();
    return t ? s + ' "' + t.slice(0, 60) + (t.length > 60 ? '...' : '') + '"' : s;
  };
  const scrollBox = (el) => {
    for (let e = el; e && e !== document.body && e !== document.documentElement; e = e.parentElement) {
      const ox = getComputedStyle(e).overflowX;
      if (ox === 'auto' || ox === 'scroll') return e;
    }
    return null;
  };
  const boxFits = (box) => box && box.getBoundingClientRect().right <= vw + 1
                                && box.getBoundingClientRect().left >= -1;
  const texOf = new Map();
  try {
    for (const m of MathJax.startup.document.math) if (m.typesetRoot) texOf.set(m.typesetRoot, m.math);
  } catch (e) {}
  const cellIndex = (el) => {
    const cell = el.closest('div.cell');
    if (!cell) return null;
    return [...document.querySelectorAll('div.cell')].indexOf(cell) + 1;
  };

  document.querySelectorAll('div.math').forEach((div, i) => {
    const eqno = div.querySelector('.eqno');
    const num = eqno ? eqno.textContent.replace(/[\u00b6#]/g, '').trim() : '';
    const mjx = div.querySelector('mjx-container');
    const src = mjx && texOf.has(mjx) ? texOf.get(mjx) : div.textContent;
    const tex = (src || '').replace(/\s+/g, ' ').trim();
    const label = (num ? 'equation ' + num : 'display equation #' + (i + 1)) + ' "' +
                  tex.slice(0, 50) + (tex.length > 50 ? '...' : '') + '"';
    if (!mjx) { out.rawtex.push({label, text: tex.slice(0, 80)}); return; }
    const math = mjx.querySelector('mjx-math') || mjx;
    const content = math.getBoundingClientRect().width;
    // The room the equation has: its own box (the mjx-container), or the math block if that box
    // is wider than the block (then it spills out and the block is what a reader sees).
    const box = Math.min(mjx.getBoundingClientRect().width, div.getBoundingClientRect().width);
    const sb = scrollBox(math);
    out.equations.push({label, content, box, scrolls: !!(sb && boxFits(sb) && sb.clientWidth <= box + 1)});
  });

  document.querySelectorAll('div.cell_output pre, div.output pre, div.cell_output table').forEach((el) => {
    const isTable = el.tagName === 'TABLE';
    const content = isTable ? el.getBoundingClientRect().width : el.scrollWidth;
    const host = isTable ? (el.closest('div.cell_output') || el.parentElement) : el;
    const box = isTable ? host.clientWidth : el.clientWidth;
    const lines = (el.innerText || '').split('\n');
    let longest = '';
    for (const l of lines) if (l.length > longest.length) longest = l;
    const cell = cellIndex(el);
    const label = (cell ? 'output of cell ' + cell : 'output') + ' "' +
                  longest.trim().slice(0, 60) + (longest.trim().length > 60 ? '...' : '') + '"';
    const sb = scrollBox(el);
    out.outputs.push({label, content, box, chars: longest.length,
                      scrolls: !!(sb && boxFits(sb) && sb.clientWidth <= box + 1)});
  });

  document.querySelectorAll('img').forEach((img, i) => {
    const fig = img.closest('figure');
    const num = fig && fig.querySelector('.caption-number');
    const r = img.getBoundingClientRect();
    // its room: the figure (or output) that holds it, whose box may scroll sideways
    const host = fig || img.closest('div.cell_output') || img.parentElement;
    const box = host.clientWidth;
    const sb = scrollBox(img);
    out.images.push({label: (num ? num.textContent.trim() : 'image #' + (i + 1)) + ' ' +
                            img.getAttribute('src'),
                     srcAttr: img.getAttribute('src') || '', src: img.currentSrc || img.src,
                     complete: img.complete,
                     naturalWidth: img.naturalWidth, shownWidth: r.width, content: r.width, box,
                     scrolls: !!(sb && boxFits(sb) && sb.clientWidth <= box + 1),
                     alt: img.getAttribute('alt') || '', visible: r.width > 0 && r.height > 0});
  });

  const texPattern = /\\\(|\\\[|\$\$|\\begin\{|\$[^$\n]{0,200}?\\[A-Za-z]+[^$\n]{0,200}?\$/;
  const skip = 'pre, code, script, style, textarea, mjx-container, .math, .highlight, noscript';
  const article = document.querySelector('article') || document.body;
  const walker = document.createTreeWalker(article, NodeFilter.SHOW_TEXT);
  for (let n = walker.nextNode(); n; n = walker.nextNode()) {
    const p = n.parentElement;
    if (!p || p.closest(skip)) continue;
    const m = n.textContent.match(texPattern);
    if (m) out.rawtex.push({label: describe(p), text: m[0].slice(0, 80)});
  }
  document.querySelectorAll('span.math').forEach((s) => {
    if (!s.querySelector('mjx-container'))
      out.rawtex.push({label: describe(s), text: s.textContent.slice(0, 80)});
  });
  // MyST left as typed: a directive fence or a role in what a reader sees. Code cells' source
  // and inline code literals may show such syntax on purpose; prose, literal blocks and
  // outputs may not.
  const markupPattern = /(?:`{3,}|:{3,})\{[A-Za-z][\w:-]*\}|\{(?:[a-z]+:)?[a-z][\w-]*\}`[^`\n]+`/;
  const markupSkip = 'div.cell_input, script, style, textarea, code.literal, mjx-container';
  const walker2 = document.createTreeWalker(article, NodeFilter.SHOW_TEXT);
  out.rawmarkup = [];
  for (let n = walker2.nextNode(); n; n = walker2.nextNode()) {
    const p = n.parentElement;
    if (!p || p.closest(markupSkip)) continue;
    const m = n.textContent.match(markupPattern);
    if (m) out.rawmarkup.push({label: describe(p.closest('pre, p, li, td, div') || p),
                               text: m[0].slice(0, 80)});
  }
  // A rich object printed as the text a notebook shows when it cannot render it: an
  // estimator's HTML-repr fallback, a default object repr, a figure's text stand-in.
  const reprPattern = new RegExp([
    /In a Jupyter environment, please rerun this cell to show the HTML representation/.source,
    /On GitHub, the HTML representation is unable to render/.source,
    /<[\w.]+ object at 0x[0-9a-fA-F]+>/.source,
    /<Figure size [\d.]+x[\d.]+ with \d+ Axes>/.source,
  ].join('|'));
  out.reprs = [];
  document.querySelectorAll('div.cell_output, div.output').forEach((el) => {
    if (el.parentElement && el.parentElement.closest('div.cell_output, div.output')) return;
    const m = (el.textContent || '').match(reprPattern);
    if (m) out.reprs.push({label: (cellIndex(el) ? 'output of cell ' + cellIndex(el) : 'output'),
                           text: m[0].slice(0, 80)});
  });
  // An index entry that lost its title: a link that is the whole of its table cell or list
  // item shows the bare number Sphinx falls back to ("Exercise 27"). In a sentence, "see
  // Exercise 6" is a numbered reference as meant.
  out.untitled = [];
  const squash = (t) => (t || '').replace(/\s+/g, ' ').trim();
  document.querySelectorAll('a.reference').forEach((a) => {
    const t = squash(a.textContent);
    if (!/^(Exercise|Solution|Algorithm|Theorem|Lemma|Definition)\s+\d+(\.\d+)*$/.test(t)) return;
    const entry = a.closest('td, th, li, dt');
    if (entry && squash(entry.textContent) === t)
      out.untitled.push({label: 'link to ' + (a.getAttribute('href') || '?'), text: t});
  });
  const seenErr = new Set();
  document.querySelectorAll('mjx-merror, [data-mjx-error]').forEach((e) => {
    const c = e.closest('mjx-container');
    if (seenErr.has(c || e)) return;
    seenErr.add(c || e);
    out.merrors.push({label: c && texOf.has(c) ? '"' + texOf.get(c).slice(0, 60) + '"' : describe(e),
                      text: e.getAttribute('data-mjx-error') || e.textContent.slice(0, 80)});
  });

  if (out.scrollWidth > vw + 1) {
    const culprits = [];
    for (const el of document.body.querySelectorAll('*')) {
      const r = el.getBoundingClientRect();
      if (r.right <= vw + 1 || r.width === 0) continue;
      const sb = scrollBox(el.parentElement);
      if (sb && boxFits(sb)) continue;                  // contained by a scroll box that fits
      let hidden = false;
      for (let e = el; e && e !== document.body; e = e.parentElement) {
        const cs = getComputedStyle(e);
        if (cs.position === 'fixed' || cs.visibility === 'hidden' || cs.display === 'none') {
          hidden = true;
          break;
        }
        // clipped by an ancestor that itself fits: it cannot widen the page
        if (e !== el && (cs.overflowX === 'hidden' || cs.overflowX === 'clip') && boxFits(e)) {
          hidden = true;
          break;
        }
      }
      if (hidden) continue;
      culprits.push({el, right: r.right});
    }
    // the innermost overflowing elements name the cause best
    const inner = culprits.filter((c) => !culprits.some((d) => d !== c && c.el.contains(d.el)));
    inner.sort((a, b) => b.right - a.right);
    out.sideways = inner.slice(0, 3).map((c) => ({label: describe(c.el), right: c.right}));
  }
  return out;
}
"""


# Before measuring: MathJax started (if the page loads it; within the page timeout) and done
# typesetting (its startup promise), the fonts in use loaded, then animation frames until the
# layout stops changing (two frames alike). A condition, not a fixed pause: a still page is
# measured at once, a moving one is waited for, at most SETTLE_MS after typesetting (then it is
# measured as it is).
SETTLE_MS = 2000
SETTLE_JS = r"""
async ([startLimit, limit]) => {
  const frame = () => new Promise((resolve) => requestAnimationFrame(() => resolve()));
  const started = () => window.MathJax && MathJax.startup && MathJax.startup.promise;
  for (const t = performance.now(); document.querySelector('script[src*="mathjax"]') && !started();
       await frame())
    if (performance.now() - t > startLimit)
      throw new Error('MathJax did not start in ' + startLimit + ' ms');
  if (started()) await MathJax.startup.promise;
  const t0 = performance.now();                                   // the settling limit starts here
  const signature = () => {
    const d = document.documentElement;
    document.body && document.body.getBoundingClientRect();      // lay out: fonts in use are requested
    return [d.scrollWidth, d.scrollHeight, document.querySelectorAll('mjx-container').length,
            [...document.images].filter((i) => i.complete).length, document.fonts.status].join();
  };
  let last = signature();
  await document.fonts.ready;
  await frame();
  for (;;) {
    await frame();
    const now = signature();
    if (now === last && document.fonts.status === 'loaded') return performance.now() - t0;
    if (performance.now() - t0 > limit) return -1;
    last = now;
    await document.fonts.ready;
  }
}
"""


def _quiet_handler(root):
    class Handler(http.server.SimpleHTTPRequestHandler):
        def __init__(self, *a, **kw):
            super().__init__(*a, directory=str(root), **kw)

        def log_message(self, *args):
            pass

        def send_response(self, code, message=None):
            super().send_response(code, message)
            if code == 200:
                # the build does not change during a check: the browser may keep what it fetched
                # (MathJax, the theme) instead of asking again on every page
                self.send_header("Cache-Control", "max-age=3600")

    return Handler


class _Server:
    """A loopback HTTP server for the build directory, on a free port."""

    def __init__(self, root):
        self.httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), _quiet_handler(root))
        self.base = f"http://127.0.0.1:{self.httpd.server_address[1]}/"
        self.thread = threading.Thread(target=self.httpd.serve_forever, daemon=True)

    def __enter__(self):
        self.thread.start()
        return self

    def __exit__(self, *exc):
        self.httpd.shutdown()
        self.httpd.server_close()


def is_redirect(path):
    """A page that only forwards the reader elsewhere (Jupyter Book's root index.html)."""
    head = Path(path).read_bytes()[:2048].decode("utf-8", "replace").lower()
    return 'http-equiv="refresh"' in head and "<body" not in head


def find_pages(root):
    """Every HTML page of the build (not the theme's static files, not redirects)."""
    root = Path(root)
    pages = []
    for p in sorted(root.rglob("*.html")):
        rel = p.relative_to(root)
        if rel.parts[0] in SKIP_DIRS or is_redirect(p):
            continue
        pages.append(rel.as_posix())
    return pages


def _check_page(page_obj, url, page, width, root, base, args, result, events, screenshot=None):
    fails = result.failures

    def fail(kind, element, detail):
        fails.append(Failure(page, width, kind, element, detail))

    events.clear()
    try:
        page_obj.goto(url, wait_until="load", timeout=args.timeout * 1000)
        page_obj.evaluate(SETTLE_JS, [args.timeout * 1000, SETTLE_MS])
        m = page_obj.evaluate(MEASURE_JS)
    except Exception as exc:                            # a page that cannot be loaded or measured
        fail("load", url, f"{type(exc).__name__}: {str(exc).splitlines()[0]}")
        m = None
    if screenshot is not None:
        screenshot.parent.mkdir(parents=True, exist_ok=True)
        try:
            page_obj.screenshot(path=str(screenshot), full_page=True)
        except Exception:
            pass
    # Leave the page before reading its events: whatever it logs until it is unloaded is its
    # own, not the next page's.
    try:
        page_obj.goto("about:blank", wait_until="load", timeout=args.timeout * 1000)
    except Exception:                                   # pragma: no cover
        pass
    for kind, element, detail in events:
        fail(kind, element, detail)
    if m is None:
        return
    desktop = width >= 1000

    def widest_and_overflowing(items, kind, desktop_detail):
        """The widest of ``items`` (by content / box), and a failure for each that overflows:
        at desktop width any overflow, at phone width only one without its own scroll box."""
        widest = None
        for it in items:
            if (widest is None
                    or it["content"] / max(it["box"], 1) > widest["content"] / max(widest["box"], 1)):
                widest = it
            if it["content"] > it["box"] + 1:
                size = f"{it['content']:.0f} px wide in a {it['box']:.0f} px box"
                if desktop:
                    fail(kind, it["label"], size + desktop_detail(it))
                elif not it["scrolls"]:
                    fail(kind, it["label"], size + " with no scroll box of its own")
        return widest

    result.n_equations = len(m["equations"])
    result.widest_equation = widest_and_overflowing(
        m["equations"], "equation",
        lambda eq: " (it scrolls, but at desktop width it must fit: break it over lines)"
        if eq["scrolls"] else ", cut off")
    result.n_outputs = len(m["outputs"])
    result.widest_output = widest_and_overflowing(
        m["outputs"], "output", lambda o: f" ({o['chars']} characters on its longest line)")

    if m["scrollWidth"] > m["vw"] + 1:
        culprits = ("; ".join(f"{c['label']} (to {c['right']:.0f} px)" for c in m["sideways"])
                    or "unknown element")
        fail("sideways", "page", f"scrolls sideways: {m['scrollWidth']} px of content in a "
                                 f"{m['vw']} px viewport; {culprits}")

    result.n_images = sum(1 for i in m["images"] if i["visible"])
    widest_and_overflowing([i for i in m["images"] if i["visible"] and i["complete"]], "image-width",
                           lambda i: ": a figure must fit the desktop column")
    for img in m["images"]:
        if not img["complete"] or img["naturalWidth"] == 0:
            fail("image", img["label"], "failed to load")
            continue
        if not img["visible"]:
            continue
        alt = img["alt"].strip()
        if width != widths_first(args):
            alt = None                                  # judged once, at the first width
        if alt is None:
            pass
        elif (not alt or alt == img["srcAttr"]
              or alt.lower().endswith((".png", ".jpg", ".jpeg", ".svg", ".gif"))):
            fail("alt-text", img["label"], f"alt text {alt!r} does not say what the figure shows")
        path = _local_path(img["src"], base, root)
        if path is None or not path.is_file():
            continue
        px, estimated = image_text_px(path.read_bytes(), img["naturalWidth"], img["shownWidth"])
        if px is None:
            continue
        entry = {"px": px, "label": img["label"], "estimated": estimated}
        if result.smallest_text is None or px < result.smallest_text["px"]:
            result.smallest_text = entry
        if estimated and not args.allow_unknown_images:
            fail("image-text", img["label"],
                 f"no text-size metadata (make it under companion.support.plotting.use_book_style()); "
                 f"about {px:.1f} px if its text is matplotlib's default 10 pt at 100 dpi")
        elif not estimated and px < args.min_text_px:
            fail("image-text", img["label"], f"smallest text shown {px:.1f} px (< {args.min_text_px:g} px)")

    for r in m["rawtex"]:
        fail("raw-tex", r["label"], f'TeX left untypeset: "{r["text"]}"')
    for r in m["merrors"]:
        fail("mathjax-error", r["label"], r["text"])
    if width == widths_first(args):                     # text defects: judged at one width
        for r in m["rawmarkup"]:
            fail("raw-markup", r["label"], f'MyST markup shown as text: "{r["text"]}"')
        for r in m["reprs"]:
            fail("repr-fallback", r["label"], f'a rich output printed as its fallback text: "{r["text"]}"')
        for r in m["untitled"]:
            fail("untitled-link", r["label"], f'shows "{r["text"]}" instead of its title')


def widths_first(args):
    return args.widths[0]


def _local_path(url, base, root):
    if not url.startswith(base):
        return None
    rel = unquote(urlparse(url).path).lstrip("/")
    return Path(root) / rel


def check_site(root, *, widths=(DESKTOP, PHONE), pages=None, screenshots=None,
               min_text_px=MIN_TEXT_PX, allow_unknown_images=False,
               chromium=None, timeout=60, progress=None):
    """Check every page of the build in ``root``; returns a :class:`Report`."""
    from playwright.sync_api import sync_playwright

    root = Path(root)
    if not (root / "index.html").is_file() and not pages:
        raise FileNotFoundError(f"{root} has no index.html: build the book first (make book)")
    pages = list(pages) if pages else find_pages(root)
    args = argparse.Namespace(min_text_px=min_text_px, allow_unknown_images=allow_unknown_images,
                              timeout=timeout, widths=tuple(widths))
    chromium = chromium or os.environ.get("CHROMIUM", "/usr/bin/chromium")
    if not Path(chromium).is_file():
        raise FileNotFoundError(f"no Chromium at {chromium}: install Debian's (apt-get install chromium)")
    results, failures = [], []
    with _Server(root) as server, tempfile.TemporaryDirectory(prefix="check-html-") as profile, \
            sync_playwright() as pw:
        browser = pw.chromium.launch_persistent_context(
            profile, executable_path=chromium, headless=True, args=CHROMIUM_ARGS,
            viewport={"width": widths[0], "height": 900}, service_workers="block")
        try:
            events = []

            def on_route(route):
                url = route.request.url
                if url.startswith(server.base) or url.startswith(("data:", "blob:", "about:")):
                    route.continue_()
                else:
                    events.append(("network", url[:120], "request to leave the machine (blocked)"))
                    route.abort("blockedbyclient")

            browser.route("**/*", on_route)
            page_obj = browser.pages[0] if browser.pages else browser.new_page()
            page_obj.on("console", lambda msg: events.append(
                ("console", f"console.{msg.type}", msg.text[:300])) if msg.type == "error" else None)
            page_obj.on("pageerror", lambda exc: events.append(("console", "uncaught error", str(exc)[:300])))
            page_obj.on("response", lambda resp: events.append(
                ("image" if resp.request.resource_type == "image" else "network", resp.url[:120],
                 f"HTTP {resp.status}")) if resp.status >= 400 and resp.url.startswith(server.base) else None)
            for width in widths:
                page_obj.set_viewport_size({"width": width, "height": 900})
                for page in pages:
                    name = page[:-5] if page.endswith(".html") else page
                    result = PageResult(name, width)
                    shot = (Path(screenshots) / f"{name.replace('/', '__')}@{width}.png"
                            if screenshots else None)
                    _check_page(page_obj, server.base + page, name, width, root, server.base,
                                args, result, events, screenshot=shot)
                    results.append(result)
                    failures.extend(result.failures)
                    if progress:
                        progress(f"{name} @{width}px: {len(result.failures)} failure(s)")
        finally:
            browser.close()
    return Report(results, failures)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("build", nargs="?", default="_build/html")
    ap.add_argument("--widths", default=f"{DESKTOP},{PHONE}",
                    help="comma-separated viewport widths in CSS px (default 1280,420)")
    ap.add_argument("--pages", default=None,
                    help="comma-separated pages (paths under BUILD, e.g. book/gail.html)")
    ap.add_argument("--report", default=None, help="also write the report to this file")
    ap.add_argument("--json", default=None, help="write the measurements as JSON to this file")
    ap.add_argument("--screenshots", default=None, help="save a full-page screenshot of every page here")
    ap.add_argument("--min-text-px", type=float, default=MIN_TEXT_PX)
    ap.add_argument("--allow-unknown-images", action="store_true",
                    help="report, but do not fail on, images without text-size metadata")
    ap.add_argument("--chromium", default=None)
    ap.add_argument("--timeout", type=float, default=60, help="seconds per page load")
    a = ap.parse_args(argv)
    try:
        widths = tuple(int(w) for w in a.widths.split(","))
        if not widths or min(widths) < 200:
            raise ValueError
    except ValueError:
        ap.error(f"--widths must be comma-separated integers >= 200, got {a.widths!r}")
    try:
        report = check_site(a.build, widths=widths, pages=a.pages.split(",") if a.pages else None,
                            screenshots=a.screenshots, min_text_px=a.min_text_px,
                            allow_unknown_images=a.allow_unknown_images,
                            chromium=a.chromium,
                            timeout=a.timeout, progress=lambda s: print(s, file=sys.stderr, flush=True))
    except (FileNotFoundError, ImportError) as exc:
        print(f"check_html: {exc}", file=sys.stderr)
        return 2
    text = report.text()
    sys.stdout.write(text)
    if a.report:
        Path(a.report).write_text(text)
    if a.json:
        Path(a.json).write_text(json.dumps([dataclasses.asdict(r) for r in report.results], indent=1))
    return 0 if report.ok else 1


if __name__ == "__main__":
    sys.exit(main())
