site_name: usv-guidance
site_description: Collision-avoidance guidance for unmanned surface vessels (LSDA-APF, COLREGS, MAVLink)
docs_dir: docs
strict: true
theme:
  name: material
  features:
    - content.code.copy
    - navigation.sections
markdown_extensions:
  - tables
  - admonition
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true
      dedent_subsections: true
nav:
  - Home: index.md
  - Design: design.md
  - Scenarios and the simulator: scenarios.md
  - Missions: missions.md
  - Real waters: charts.md
  - The daemon (operator manual): daemon.md
  - On a real boat: companion.md
  - Evaluation: evaluation.md
  - Benchmarks: benchmarks.md
  - What is where: layout.md
  - Development: development.md
  - Changelog: changelog.md
