site_name: kdhd-drake
site_description: Fractional-order (KDHD) impedance control of robots on Drake
docs_dir: docs
site_dir: site
# The scripts beside the pages build them; they are not pages to publish.
exclude_docs: |
  *.py
extra_css: [stylesheets/extra.css]
theme:
  name: material
  features: [navigation.sections]
plugins:
  - search
  - gen-files:
      scripts: [docs/gen_reference.py]
  - markdown-exec
  - mkdocstrings:
      handlers:
        python:
          options: {show_source: false, docstring_style: sphinx, show_root_heading: true, heading_level: 3}
markdown_extensions: [tables, admonition, toc, pymdownx.superfences]
validation:
  links: {not_found: warn, anchors: warn}
  omitted_files: warn
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - The paper: paper.md
  - Robots:
      - Your own robot: robots.md
      - A 7-DOF arm: arm.md
      - The Stewart platform: stewart.md
      - Your own parallel robot: parallel.md
  - Capabilities:
      - Contact: contact.md
      - Force: force.md
      - Orders and frequency: orders.md
      - Changing impedance while it runs: safe-changes.md
      - Which impedances are passive (Z-width): zwidth.md
      - Sweeps and tuning: sweeps.md
      - Hardware: hardware.md
      - The LCM bus: bridge.md
      - On a real Franka: franka.md
      - Interactive: interactive.md
  - Performance and accuracy: performance.md
  - Tests: tests.md
  - Tutorials:
      - Your first run: tutorials/first-run.md
      - Your own diagram: tutorials/own-diagram.md
      - A sweep and a tuning: tutorials/sweep-and-tune.md
  - Reference:
      - Scenario keys: reference/scenario.md
      - Command line: reference/cli.md
      - API: reference/api.md
