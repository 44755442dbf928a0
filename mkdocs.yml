site_name: pointloc
site_description: Pointing-based object localisation with a stereo pair, and people detection from depth
repo_name: pointloc
docs_dir: docs
strict: true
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
      - Overview notebook: notebooks/00-overview.ipynb
  - API:
      - Geometry core: api/core.md
