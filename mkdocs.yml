site_name: reduced-model
site_description: A reduced fluid-structure solver of velum collapse in sleep apnea, and the CFD suite that verifies it
repo_name: reduced-model
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
  palette:
    - scheme: default
hooks:
  - docs/hooks.py
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: sphinx
            show_source: false
            show_root_heading: true
            heading_level: 3
            members_order: source
markdown_extensions:
  - admonition
  - pymdownx.details
  - pymdownx.superfences
  - tables
  - toc:
      permalink: true
nav:
  - Home: index.md
  - Guide:
      - Install: guide/install.md
      - The reduced solver: guide/reduced-solver.md
      - Case keys: guide/keys.md
      - Your own velum: guide/custom-outline.md
      - Outputs and ParaView: guide/outputs.md
      - The CFD pipeline: guide/cfd-pipeline.md
      - The gate and tolerances: guide/gate.md
      - The code's layout: guide/layout.md
  - Theory:
      - The coupled model: theory/model.md
      - Flow models: theory/flow-models.md
      - The reduced-order velum: theory/reduced-order.md
      - Finite strain: theory/finite-strain.md
      - The elastic body: theory/elastic-body.md
      - The in-vitro set-up: theory/invitro.md
      - The CFD reference: theory/cfd.md
      - The channels in 3D: theory/three-d.md
  - Verification: verification.md
  - Sensitivity: sensitivity.md
  - Performance: performance.md
  - API: api.md
  - Changelog: changelog.md
