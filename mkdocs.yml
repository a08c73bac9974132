site_name: fisxkit
site_description: Lagrangian particle physics with projected shadow particles
docs_dir: docs
site_dir: site
strict: true
nav:
  - Scene format: scene-format.md
  - Python API: api.md
  - Gallery: gallery.md
  - Writing a plugin: plugins.md
  - Physics: physics.md
  - Architecture: architecture.md
  - Performance: performance.md
  - Validation: validation.md
  - Accuracy: accuracy.md
  - Stability: stability.md
  - Rendering: rendering.md
  - Scale-out: scale-out.md
  - Safety: safety.md
  - Toolkit: toolkit.md
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            show_source: false
            show_root_heading: true
            heading_level: 3
            docstring_style: sphinx
