// MathJax configuration for pymdownx.arithmatex (generic mode): \( ... \) inline, \[ ... \] display.
// MathJax itself is vendored in javascripts/vendor/ (loaded after this file) and typesets the page
// once at start-up; the subscription below re-typesets only when the theme swaps page content
// without a reload (navigation.instant), i.e. once MathJax has started.
window.MathJax = {
  tex: {
    inlineMath: [["\\(", "\\)"]],
    displayMath: [["\\[", "\\]"]],
    processEscapes: true,
    processEnvironments: true,
    // A TeX error shows as an error in the page and in the console (where the browser test of
    // the site looks), instead of being passed off as plain text by noerrors / noundefined.
    packages: { "[-]": ["noerrors", "noundefined"] },
    formatError(jax, err) {
      console.error("MathJax TeX error: " + err.message);
      return jax.formatError(err);
    },
  },
  options: {
    ignoreHtmlClass: ".*|",
    // arithmatex: formulas in the page; md-ellipsis: a heading's formula in the table of
    // contents (the toc extension keeps its TeX but drops the arithmatex span around it).
    processHtmlClass: "arithmatex|md-ellipsis",
  },
};

let mathjaxFirstPage = true;
document$.subscribe(() => {
  if (mathjaxFirstPage || !(window.MathJax.startup && window.MathJax.startup.output)) {
    mathjaxFirstPage = false;
    return;
  }
  MathJax.startup.output.clearCache();
  MathJax.typesetClear();
  MathJax.texReset();
  MathJax.typesetPromise();
});
