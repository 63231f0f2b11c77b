# Mirrors pyproject.toml; used only when snakemake is run with --software-deployment-method conda.
channels:
  - conda-forge
  - nodefaults
dependencies:
  - python=3.11
  - pip
  - pip:
      - -e ../..
