# The documentation site: `pip install -e '.[docs]' && mkdocs build --strict`
# (the site goes to site/; `mkdocs serve` shows it while editing).
site_name: tr-proofs
site_description: A proof assistant for TeleoR robot programs
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
  palette:
    - scheme: default
      primary: indigo
markdown_extensions:
  - toc:
      permalink: true
  - admonition
  - tables
  - pymdownx.superfences
  - pymdownx.highlight:
      use_pygments: true
validation:
  nav:
    omitted_files: warn
    not_found: warn
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn
nav:
  - Home: index.md
  - User guide:
      - Commands: user-guide.md
      - The simulator: simulator.md
      - One property (verify): verify.md
      - Obligations per rule: obligations.md
      - Pictures and pages: reports.md
      - Logged runs (monitor): monitor.md
      - In the editor: editors.md
  - References:
      - The language: language.md
      - Proof scripts (tactics): tactics.md
  - Tutorial:
      - The paper, replayed: tutorial.md
      - The Section 4.3 derivation: turn-regression-derivation.md
      - The tower builder: tutorial-towers.md
  - Contributors:
      - A tour of the code: code-tour.md
