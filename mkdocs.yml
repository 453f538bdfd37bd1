site_name: jaxcontact
site_description: >-
  Normal impacts of spheres with DEM contact force models (Alizadeh, Bertrand & Chaouki 2013 and
  the classics), in JAX: batched, jit-compiled, differentiable.
repo_name: jaxcontact
docs_dir: docs
strict: true

# docs/bad_input.md stays where tests/bad_input_cases.py writes it; reliability.md includes it.
exclude_docs: |
  /bad_input.md
  /_hooks/

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - navigation.footer
    - toc.follow
    - content.code.copy
  palette:
    - scheme: default
      primary: indigo
      toggle:
        icon: material/brightness-7
        name: Dark mode
    - scheme: slate
      primary: indigo
      toggle:
        icon: material/brightness-4
        name: Light mode

hooks:
  - docs/_hooks/notebooks.py
  - docs/_hooks/api_coverage.py

watch:
  - jaxcontact
  - notebooks
  - benchmarks/RESULTS.md

plugins:
  - search
  - mkdocs-jupyter:
      include: ["*.ipynb"]
      execute: false  # rendered as stored; the test suite executes them (tests/test_notebooks.py)
      cache: false    # no cache folder in the work tree
      include_source: true
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            extensions:
              - docs/_hooks/griffe_init_doc.py
            docstring_style: null  # Markdown with **Arguments:** / **Returns:** sections
            show_source: false
            members_order: source
            show_root_heading: true
            show_root_full_path: true
            show_symbol_type_heading: true
            show_symbol_type_toc: true
            show_bases: false
            show_if_no_docstring: false
            merge_init_into_class: true
            separate_signature: true
            show_signature_annotations: true
            signature_crossrefs: true
            heading_level: 3
            scoped_crossrefs: true
            relative_crossrefs: true

markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - footnotes
  - tables
  - toc:
      permalink: true
  - pymdownx.betterem:  # m*, R*, E*, v_end: no emphasis inside words
      smart_enable: all
  - pymdownx.details
  - pymdownx.superfences
  - pymdownx.highlight:
      anchor_linenums: true
  - pymdownx.inlinehilite
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.snippets:
      base_path: [.]  # the repository root: docs/bad_input.md, benchmarks/RESULTS.md
      check_paths: true

extra_javascript:
  - javascripts/mathjax.js
  - https://unpkg.com/mathjax@3/es5/tex-mml-chtml.js

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - The models: models.md
  - The solve and its accuracy: solve.md
  - Derivatives: derivatives.md
  - Oblique impacts and friction: oblique.md
  - "Contact benchmarks: Chung & Ooi": contact-benchmarks.md
  - Calibration: calibration.md
  - Posterior calibration: posterior.md
  - The master path: master.md
  - Reproducing the paper: reproduce.md
  - The command line: cli.md
  - Using calibrated models in LAMMPS: lammps.md
  - Reliability: reliability.md
  - Startup and the compiled cache: startup.md
  - Benchmarks:
      - Summary: benchmarks.md
      - The full log: benchmarks-log.md
  - Equations: equations.md
  - Notebooks:
      - Overview: notebooks.md
      - notebooks/restitution_curves.ipynb
      - notebooks/calibration.ipynb
      - notebooks/posterior.ipynb
      - notebooks/model_comparison.ipynb
      - notebooks/ml_pipeline.ipynb
      - notebooks/oblique_friction.ipynb
