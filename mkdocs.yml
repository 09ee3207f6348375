site_name: nipath
site_description: Non-intersecting, curvature-bounded paths for many robots, certified.
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Maps: maps.md
  - Request and response: reference.md
  - Fleets and VDA 5050: fleets.md
  - Operating the service: operating.md
  - How it plans: how-it-plans.md
  - Benchmarks: benchmarks.md
  - Design: design.md
markdown_extensions:
  - tables
  - toc:
      permalink: true
  - admonition
  - pymdownx.superfences
hooks:
  - docs/hooks/openapi_tables.py
validation:
  links:
    not_found: warn
    absolute_links: info
    unrecognized_links: info
exclude_docs: |
  hooks/
