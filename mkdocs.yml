# The documentation site: make docs (mkdocs build --strict: a broken link, anchor or
# reference fails the build; make test builds it too). Tables are generated at build time by
# docs/hooks.py from the code and from docs/data/ (see its docstring).
site_name: mrta
site_description: >-
  Multi-robot task allocation after Lenagh (2013): a PettingZoo arena of Corobots, the
  thesis's allocators and grid, a learned allocator
docs_dir: docs
site_dir: site
strict: true
exclude_docs: |
  hooks.py
  data/
  __pycache__/
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - toc.follow
hooks:
  - docs/hooks.py
markdown_extensions:
  - tables
  - admonition
  - attr_list
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: ["."]
          options:
            docstring_style: null
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            heading_level: 3
            members_order: source
            separate_signature: true
            show_signature_annotations: true
            show_if_no_docstring: false
            filters: ["!^_"]
nav:
  - Home: index.md
  - Tutorial: tutorial.md
  - The environment:
      - Reference: env.md
      - Task files and worlds: task-files.md
      - The simulation model: model.md
      - Coordination and faults: coordination.md
      - With other RL libraries: integrations.md
  - Allocators: allocators.md
  - Evaluation: evaluation.md
  - Training: training.md
  - Results: results.md
  - Speed and determinism: performance.md
  - Extending mrta:
      - Adding an allocator: adding-an-allocator.md
      - Adding a motion model: adding-a-motion-model.md
      - Architecture: architecture.md
  - API reference: api.md
  - Measurement log: measurement-log.md
  - Changelog: changelog.md
