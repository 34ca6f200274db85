# The docs site: `make docs` builds it with --strict into site/ (git-ignored); tests/test_docs.py builds it too.
site_name: seat-env
site_description: A semi-active seat suspension with an MR damper as a numba plant, a Gymnasium env, controllers, benchmarks and a sim-to-real diagnosis
repo_name: seat-env
docs_dir: docs
site_dir: site
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - navigation.footer
    - content.code.copy
    - search.highlight
  palette:
    - scheme: default
      primary: indigo

nav:
  - Home: index.md
  - 5-minute start: getting-started.md
  - Tutorials:
      - Train a controller: tutorials/train.md
      - Benchmark it: tutorials/benchmark.md
      - Diagnose your stand: tutorials/diagnose.md
      - Deploy on a stand: tutorials/deploy.md
      - Studies over seeds (sweeps): tutorials/sweep.md
  - Guide:
      - The environment: environment.md
      - The plant model: plant-model.md
      - Commands: commands.md
      - Bad input, outputs and memory: behaviour.md
  - Formats (contracts):
      - Overview: formats/index.md
      - Measured runs: formats/measured-runs.md
      - Plant files: formats/plant-files.md
      - Diagnosis JSON: formats/diagnosis.md
      - policy.json (export): formats/policy-json.md
      - Sweep results: formats/sweep-results.md
      - Benchmark and evaluate JSON: formats/benchmark-json.md
  - Measured results:
      - Overview: results/index.md
      - Paper benchmark: results/paper-benchmark.md
      - Accuracy of the step: results/accuracy.md
      - TFE–stroke front and training: results/front.md
      - Robustness: results/robustness.md
      - Sweep seed study: results/sweep-seed-study.md
      - Diagnosis: results/diagnosis-results.md
      - "Worked example: report.md": diagnosis-example/report.md
      - Damper identification: results/damper-fit.md
      - Speed: results/speed.md
  - API reference: api.md
  - Changelog: changelog.md

# The griffe extension of the API reference is code, not a page.
exclude_docs: |
  /_griffe/

# Pages other engineers add on their branches; the lead puts them into the nav on merge.
not_in_nav: |
  /formats/sensor-chain.md
  /diagnosis-benchmark.md
  /sweeps-on-ray.md
  /performance-notes.md
  /history-notes.md

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.highlight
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
            # the docstrings are reST (simple tables, :mod: roles, :: blocks): rendered as Markdown
            extensions:
              - docs/_griffe/rest_docstrings.py:RestDocstrings
            docstring_style: google
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            heading_level: 2
            members_order: source
            filters: ["!^_"]
            show_submodules: false
            merge_init_into_class: true
            show_signature_annotations: true
            separate_signature: true
