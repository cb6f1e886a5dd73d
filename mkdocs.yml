# The documentation site: `make docs` builds it strictly (every warning an error) into site/.
# docs/hooks/generate.py adds the pages made from the code: scenarios.md (from scenarios/FORMAT.md and the
# file format's declaration) and one API reference page per module (its navigation is filled in there).
site_name: rosefly
site_description: Threat-aware air vehicle path planning, flown closed-loop on JSBSim.
docs_dir: docs
site_dir: site
strict: true
exclude_docs: |
  hooks/
theme:
  name: material
  features: [navigation.sections, navigation.indexes, content.code.copy]
hooks:
  - docs/hooks/generate.py
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
markdown_extensions:
  - admonition
  - tables
  - toc: {permalink: true}
  - pymdownx.superfences
  - pymdownx.highlight
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [build/docs-src]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: false
            show_submodules: false
            members_order: source
            filters: ["!^_"]
            heading_level: 2
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Scenario files: scenarios.md
  - Conventions: conventions.md
  - Guides:
      - Planning from Python: guides/planning.md
      - Flying and the command line: guides/flying.md
      - Batches: guides/batches.md
      - Campaigns: guides/campaigns.md
      - Regression: guides/regression.md
      - Rendezvous: guides/rendezvous.md
      - Classification: guides/classification.md
      - What a radar sees: guides/radar.md
      - Exports: guides/exports.md
      - Gymnasium: guides/gymnasium.md
      - Voronoi baseline and variable end points: guides/voronoi.md
      - Re-planning in flight: guides/replanning.md
      - Extending rosefly: guides/extending.md
  - Explanations:
      - How a flight works: explanations/flight.md
      - When things go wrong: explanations/failures.md
      - Testing: explanations/testing.md
      - The dissertation and its errata: explanations/dissertation.md
  - Measurements: measurements.md
  - API reference: []
