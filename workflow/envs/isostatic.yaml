# A conda environment that runs the whole workflow (every rule, the report, the Dask jobs):
#   conda env create -f workflow/envs/isostatic.yaml && conda activate isostatic
# and the software of every rule with `snakemake --sw-deployment-method conda`. The package itself
# is installed from this checkout with its [workflow] extra (the path is relative to this file).
name: isostatic
channels:
  - conda-forge
dependencies:
  - python >=3.11
  - numpy >=1.26
  - scipy >=1.11
  - numba >=0.59
  - snakemake >=9.0
  - dask >=2024.1
  - distributed >=2024.1
  - zarr >=3.0
  - xarray >=2024.1
  - matplotlib >=3.8
  - jsonschema >=4.0
  - pyyaml >=6.0
  - tqdm >=4.60
  - pip
  - pip:
      - -e ../..[workflow]
