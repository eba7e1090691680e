# Software of every rule (used with `snakemake --sw-deployment-method conda`); without it the
# rules run in the current environment, which needs `pip install -e .` of this repository.
channels:
  - conda-forge
dependencies:
  - python >=3.11
  - numpy >=1.26
  - scipy >=1.11
  - numba >=0.59
  - dask >=2024.1
  - distributed >=2024.1
  - zarr >=3.0
  - jsonschema >=4.0
  - pyyaml >=6.0
  - tqdm >=4.60
  - pip
  - pip:
      - -e ../..
