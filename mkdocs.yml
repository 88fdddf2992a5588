site_name: shaderlab
site_description: A hot-reloading GLSL shader lab in Python
docs_dir: docs
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight

hooks:
  - tools/docs_hooks.py

# The gallery's index.html is the gallery command's own page; the site shows its index.md instead.
exclude_docs: |
  gallery/index.html

validation:
  omitted_files: info   # a page not yet in the nav still builds; links and anchors must resolve
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            show_source: false
            show_root_heading: true
            heading_level: 3
            members_order: source
            docstring_style: google
            show_signature_annotations: true
            separate_signature: true

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Using shaderlab: usage.md
  - Command line: command-line.md
  - Command line reference: cli.md
  - Render options: render-options.md
  - Scenes:
      - Scene format: scene-format.md
      - Uniforms: uniforms.md
      - The scenes: scenes.md
      - Techniques: techniques.md
      - Shadertoy and glslViewer: shadertoy.md
      - Single files: single-files.md
      - Gallery: gallery/index.md
  - Output:
      - Production output: production.md
      - Notebooks: notebooks.md
      - Render farm: farm.md
      - Web pages: web-export.md
  - Measurements:
      - Performance: performance.md
      - Validation results: validation.md
      - Light validation: validation-light.md
  - Development:
      - Testing: testing.md
      - Debugging shaders: debugging.md
      - Testing your shaders: testing-your-shaders.md
      - Grading a class: grading.md
      - Development: development.md
      - Python API: api.md
