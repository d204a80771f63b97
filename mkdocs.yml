site_name: tough-rbsn-py
site_description: Coupled hydro-mechanics and fracture in geomaterials, in Python
docs_dir: docs
site_dir: site
theme:
  name: readthedocs
  highlightjs: false
strict: true
hooks:
  - scripts/docs_tables.py
markdown_extensions:
  - tables
  - toc:
      permalink: true
nav:
  - Home: index.md
  - Getting started: usage.md
  - User guide:
      - Grids: grids.md
      - Flow: flow.md
      - Flow in fractures: fractures.md
      - Mechanics: mechanics.md
      - Coupling: coupling.md
      - Accuracy against cost: studies.md
      - Errors and exit codes: errors.md
      - Working with other tools: interop.md
      - Running in parallel: parallel.md
  - Cases:
      - The cases: case_list.md
      - Case-file reference: cases.md
  - Theory: theory.md
  - Validation:
      - Bentonite swelling: swelling.md
      - Desiccation cracking: desiccation.md
      - Fluid-driven crack: fluid_driven_crack.md
  - Verification and benchmarks: verification.md
  - What works and what does not: status.md
  - Architecture: architecture.md
