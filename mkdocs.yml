site_name: sepmj
site_description: Stage separation analysis on MuJoCo
docs_dir: docs
# `mkdocs build --strict` runs in the tests (tests/test_docs_site.py): any
# warning, a broken link or a page left out of the navigation, fails them.
strict: true
validation:
  nav:
    omitted_files: warn
    not_found: warn
    absolute_links: warn
  links:
    not_found: warn
    absolute_links: warn
    unrecognized_links: warn
    anchors: warn

theme:
  name: material
  font: false          # no Google Fonts: the build and the site stay offline
  features:
    - navigation.sections
    - navigation.indexes
    - navigation.top
    - content.code.copy
    - search.highlight
  palette:
    - scheme: default
      primary: indigo

markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.superfences
  - pymdownx.highlight
  - pymdownx.inlinehilite

plugins:
  - search
  # The Python API, from the docstrings (docs/reference/api.md).
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            docstring_options:
              warn_missing_types: false
              returns_multiple_items: false   # a Returns: paragraph is one item
            show_source: false
            show_root_heading: true
            members_order: source
            heading_level: 2
  # The example notebooks, executed by tools/build_examples.py and committed
  # with their outputs (docs/examples/*.ipynb); rendered as they are.
  - mkdocs-jupyter:
      include: ["examples/*.ipynb"]
      execute: false
      include_source: true

not_in_nav: |
  /nesc_step_study.txt

nav:
  - Home: index.md
  - Tutorial: tutorial.md
  - How-to guides:
      - how-to/index.md
      - Describe your own vehicle: how-to/vehicle.md
      - Import an aerodynamic table: how-to/aero-table.md
      - Disperse a parameter: how-to/disperse.md
      - Reach a probability with few runs: how-to/few-runs.md
      - Run on a Dask cluster: how-to/dask.md
      - Replay one sample: how-to/replay.md
      - Make a trade study: how-to/trade-study.md
      - Use sepmj from Python: how-to/python.md
  - Examples:
      - The paper case, end to end: examples/01_paper_case.ipynb
      - Your own vehicle: examples/02_your_vehicle.ipynb
      - A rare event: examples/03_rare_event.ipynb
      - Which inputs matter?: examples/04_sensitivity.ipynb
  - Reference:
      - reference/index.md
      - Commands and options: reference/cli.md
      - Scenario keys: reference/scenario.md
      - Output files: reference/outputs.md
      - Python API: reference/api.md
  - Explanation:
      - explanation/index.md
      - "Physics: how it is built": explanation/physics.md
      - Proximity aerodynamics: explanation/proximity-aero.md
      - Any vehicle: explanation/vehicles.md
      - Commands, exit codes and outputs: explanation/commands.md
      - Seeing the separation: explanation/seeing.md
      - Uncertainty analysis: explanation/uncertainty.md
      - Statistics that reach the answer: explanation/statistics.md
      - Running on a Dask cluster: explanation/cluster.md
      - The paper case: explanation/paper-case.md
      - Verification: explanation/verification.md
      - Performance: explanation/performance.md
      - Limitations: explanation/limitations.md
      - "Security: the sockets sepmj opens": explanation/security.md
