// The book's own script (html_js_files in _config.yml).
//
// On a phone a figure keeps the width at which its text is readable (book.css), so it may be
// wider than the column and scroll sideways inside its box. Mark those figures, on load and
// whenever the width changes, so that their captions can say so.
(function () {
  "use strict";
  function mark() {
    document.querySelectorAll(".bd-article figure").forEach(function (fig) {
      var box = fig.querySelector("a.image-reference") || fig;
      fig.classList.toggle("scrolls-x", box.scrollWidth > box.clientWidth + 1);
    });
  }
  window.addEventListener("load", mark);
  window.addEventListener("resize", mark);
})();
