# isostatic workflow configuration (validated against workflow/schemas/config.schema.json
# by isostatic.config before any job runs; unknown keys are errors).
# Lengths in mean bead diameters.
seed: 2012

sweep:
  sequential:
    bidisperse_alpha: [1.4, 2.0, 2.5, 3.0, 3.5]
    polydisperse_alpha: [1.1, 2.0, 3.0, 6.0]
    n_beads: [512]
    width: null        # null -> max(sqrt(n_beads), the builder's minimum width for alpha)
  lattice:
    kind: [diagonal, kagome_horizontal, kagome_vertical]
    beta: [0.2]        # position noise, in bead radii
    n_beads: [2340]
  isotropic:
    alpha: [1.4]
    n_beads: [64, 128, 256, 512]

# Small ensembles for a quick full run; the paper averaged thousands of realisations.
ensemble:
  packs: {sequential: 4, lattice: 2, isotropic: 2}
  forcings_per_pack: {sequential: 10, lattice: 20, isotropic: 5}
  max_failure_rate: 0.5

response:
  depth: 5.0           # depth of the response line below the forcing point
  bin_width: 0.5
  strip_height: 1.0

dask:
  scheduler: null      # e.g. tcp://127.0.0.1:8786 to use an existing Dask cluster
