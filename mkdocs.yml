# Documentation site: `mkdocs serve` (live preview at http://127.0.0.1:8000) or
# `mkdocs build --strict` (static site in site/). tests/test_docs.py runs the strict build in CI.
site_name: tstoolbox
site_description: Takagi–Sugeno convex modelling and PDC/LMI control design in Python
site_url: ""
# The built site works opened straight from disk (file://, no server, no network) as well as
# served: page links end in .html, and the offline plugin ships the search index as a script.
use_directory_urls: false
docs_dir: docs
strict: true

theme:
  name: material
  font: false  # the system's fonts: the theme's default web fonts would come from a third-party server
  features:
    - navigation.sections
    - navigation.top
    - toc.integrate  # the page's contents in the left sidebar: room for a wide column (extra.css)
    - content.code.copy
    - search.highlight
  palette:
    - scheme: default
      primary: indigo

validation:
  nav:
    omitted_files: warn
    not_found: warn
    absolute_links: warn
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn

plugins:
  - search
  - offline
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [., cases]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            show_symbol_type_heading: true
            show_signature_annotations: true
            separate_signature: true
            members_order: source
            merge_init_into_class: true
            filters: ["!^_"]

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.highlight:
      pygments_lang_class: true  # a language-* class on each block (extra.css wraps printed output)
  - pymdownx.inlinehilite
  - pymdownx.superfences
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.snippets:
      base_path: [.]
      check_paths: true

# MathJax is served by the site itself (vendored by tools/vendor_js.py, Apache-2.0 licence
# beside it), never from a CDN: the site renders with no network (tests/test_docs_browser.py).
extra:
  # The offline plugin's web-worker shim for file:// pages (search), vendored too, so that the
  # plugin does not add its CDN copy.
  polyfills:
    - javascripts/vendor/iframe-worker-1.0.4/shim.js

extra_css:
  - stylesheets/extra.css

extra_javascript:
  - javascripts/mathjax.js
  - javascripts/open-source.js
  - javascripts/vendor/mathjax-3.2.2/tex-chtml-full.js

nav:
  - Home: index.md
  - Installation: install.md
  - User guide:
      - Your first TS model: modelling.md
      - Designing a PDC controller: design.md
      - LQR then verify: lqr-then-verify.md
      - Verdicts and what they prove: verdicts.md
      - Assumptions of each theorem: assumptions.md
      - Gain headers for embedded targets: embedded.md
      - The closed loop: closed-loop.md
      - Disturbances, observers, domains: catalog.md
      - "Worked examples: models as they come": examples.md
      - Saving and loading results: saving.md
      - Adding a case study: cases.md
      - Adding a theorem: adding-a-theorem.md
  - Pendubot case study:
      - Overview: pendubot/index.md
      - Comparison with the paper: pendubot/comparison.md
      - Errata: pendubot/errata.md
      - Beyond the paper: pendubot/beyond.md
      - API: pendubot/api.md
  - Theory: theory.md
  - Performance: performance.md
  - API changes: changes.md
  - API reference:
      - Modelling: api/modelling.md
      - LMI regions: api/regions.md
      - PDC synthesis: api/design.md
      - Non-quadratic design: api/nonquadratic.md
      - Analysis and LQR-then-verify: api/analysis.md
      - H∞, observers, decay, domains: api/catalog.md
      - Feasibility sweeps: api/sweeps.md
      - Closed loop and simulation: api/simulation.md
      - Options and the pipeline: api/pipeline.md
      - Code generation: api/codegen.md
      - Saving results: api/saving.md
