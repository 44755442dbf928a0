site_name: pointloc
site_description: Pointing-based object localisation with a stereo pair, and people detection from depth
repo_name: pointloc
docs_dir: docs
strict: true
validation:
  links:
    anchors: warn   # a link to a missing #anchor fails the strict build
hooks:
  - tools/mkdocs_toc.py
theme:
  name: material
  features: [navigation.sections, content.code.copy]
plugins:
  - search
  - mkdocs-jupyter:
      execute: false
      include: ["notebooks/*.ipynb"]
      include_source: false
  - mkdocstrings:
      handlers:
        python:
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            members_order: source
            merge_init_into_class: true
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.arithmatex:
      generic: true
nav:
  - Home: index.md
  - Architecture: architecture.md
  - Datasets: datasets.md
  - Chapters:
      - "0 Overview": notebooks/00-overview.ipynb
      - "0 Studio": chapters/00-studio.md
      - "0 Studio notebook": notebooks/00-studio.ipynb
      - "1 Calibration": chapters/01-calibration.md
      - "1 Calibration notebook": notebooks/01-calibration.ipynb
      - "2 Feature detection": chapters/02-feature-detection.md
      - "2 Feature detection notebook": notebooks/02-feature-detection.ipynb
      - "3 Line of sight": chapters/03-line-of-sight.md
      - "3 Line of sight notebook": notebooks/03-line-of-sight.ipynb
      - "4 Fundamental matrix": chapters/04-fundamental-matrix.md
      - "4 Fundamental matrix notebook": notebooks/04-fundamental-matrix.ipynb
      - "5 Depth": chapters/05-depth.md
      - "5 Depth notebook": notebooks/05-depth.ipynb
      - "6 People from depth": chapters/06-human-detection.md
      - "6 People notebook": notebooks/06-human-detection.ipynb
      - "6 People history": history/06-human-detection-rounds.md
      - "7 Robot motion": chapters/07-robot-motion.md
      - "7 Robot notebook": notebooks/07-robot-motion.ipynb
  - API:
      - Geometry core: api/core.md
      - Studio: api/studio.md
      - Chapters 1-5: api/chapters.md
      - Chapter 6: api/humans.md
      - Chapter 7: api/robot.md
      - Pipelines: api/pipelines.md
