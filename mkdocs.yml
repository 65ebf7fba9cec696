site_name: rfpt-jax
site_description: JAX-vectorised parameter sweeps and bifurcation explorer for Robust Fixed Point Transformation controllers
repo_name: rfpt-jax
docs_dir: docs
strict: true
validation:
  anchors: warn
  unrecognized_links: warn

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight
  palette:
    - scheme: default
      primary: indigo

hooks:
  - docs/hooks.py
  - scripts/make_docs_figures.py

exclude_docs: |
  hooks.py
  reference/config_keys.yaml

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
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true
  - pymdownx.arithmatex:
      generic: true

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: sphinx
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            heading_level: 2
            members_order: source
            show_signature_annotations: true
            separate_signature: true
            merge_init_into_class: true

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - User guide:
      - Command line and plots: guide/cli.md
      - Configs and grids: guide/configs.md
      - Regimes and their rules: guide/regimes.md
      - Closed-loop sweeps: guide/closed-loop.md
      - Continuation (orbit diagrams): guide/continuation.md
      - Bifurcation analysis: guide/bifurcation.md
      - Basins of initial inputs: guide/basins.md
      - Adaptive refinement: guide/refinement.md
      - Multi-process and multi-host: guide/parallel.md
      - Resume and reliability: guide/reliability.md
      - float32: guide/float32.md
      - Your own plant: guide/own-plant.md
      - Your own map or response function: guide/own-map.md
      - Development: guide/development.md
  - Plants:
      - plants/index.md
      - Affine response (4.1, 4.2): plants/affine.md
      - TORA (4.1.1, 5.1.3): plants/tora.md
      - Van der Pol (4.3): plants/vanderpol.md
      - 2-DoF springs (3.1.1, 5.1.2): plants/springs2dof.md
      - Cart-beam-hamper (3.1.3): plants/cartbeam3dof.md
      - Brusselator (3.2.3): plants/brusselator.md
      - Brusselator CSTR (3.2.4-3.2.8): plants/brusselator_cstr.md
      - Luenberger observer (5.2): plants/luenberger.md
      - Aeroelastic wing (6.1.1): plants/wing.md
      - Small aeroplane (6.1.2): plants/aeroplane.md
      - DC-motor WMR (6.2): plants/wmr_dc.md
      - 4th-order SISO (6.3.1): plants/spring4.md
      - Two masses (6.3.2): plants/twomass.md
      - Caster cart (6.4): plants/caster_cart.md
  - Thesis:
      - Reproduction: thesis.md
      - Bifurcations of the RFPT map: bifurcations-rfpt.md
      - Readings of the thesis: readings.md
  - Notebooks:
      - notebooks/01_affine_fixed_point.md
      - notebooks/02_bounded_rfpt.md
      - notebooks/03_truncated_sigmoid.md
      - notebooks/04_tora_precursor.md
      - notebooks/05_springs_cartbeam.md
      - notebooks/06_brusselator.md
      - notebooks/07_luenberger.md
      - notebooks/08_chapter6_plants.md
      - notebooks/09_bifurcations.md
  - Gallery: gallery.md
  - Explorer: explorer.md
  - Reference:
      - Configuration: reference/config.md
      - File format: reference/file-format.md
      - Python API: reference/api.md
  - Benchmarks: benchmarks.md
  - Changelog: changelog.md
