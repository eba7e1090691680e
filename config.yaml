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
    placement: anywhere  # the paper's "lowest point with two contacts"; from_above: vertical drop only
    floor: drawn       # floor beads drawn from the pack's size distribution; bumpy | flat: unit beads
  lattice:
    kind: [diagonal, kagome_horizontal, kagome_vertical, kagome_horizontal_open]
    beta: [0.2]        # position noise, in bead radii
    n_beads: [2340]
  isotropic:
    alpha: [1.4]
    n_beads: [64, 128, 256, 512]

# Small ensembles for a quick full run (see README for the measured wall time on 2 cores);
# workflow/profiles/paper/config.yaml has the paper's ensemble sizes.
ensemble:
  packs: {sequential: 60, lattice: 20, isotropic: 30}
  forcings_per_pack: {sequential: 20, lattice: 20, isotropic: 20}
  max_failure_rate: 0.5

response:
  depth: 5.0           # depth of the response line below the forcing point
  depths: [3, 4, 5, 6, 7, 8, 9, 10, 11, 12]   # lines whose cone peaks are fitted against depth
  bin_width: 0.5
  strip_height: 1.0
  surface_band: 2.0    # sequential/lattice forcing beads: within this of the local top surface
  floor_margin: 1.0    # ... and at least depth + floor_margin above the floor
  isotropic_floor_margin: 2.0   # isotropic forcing beads: at least depth + 2 above the floor
  cluster_max_beads: null       # null: ceil((k + 2) / 2) beads for k floppy modes (the paper's k + 2 forces)
  isotropic_n_splits: 25        # random splits per N_R of the noise function
  solver: auto                  # sequential/lattice responses: auto, or lu for tall packs (N > ~6,000; BENCHMARKS.md)

moduli:
  bootstrap: 1000      # bootstrap resamples over packs for the power-law fits
  margin: 0.1          # fraction of L excluded at each side of the stress region

# Contact swaps (paper Sec. VI, Fig. FixContactAngles): a few packs of the sequential bidisperse 1.4
# point and of the largest isotropic point, swapped toward a flat / the sequential P(theta).
contact_swaps:
  packs: 6
  forcings_per_pack: 20
  neighbour_factor: 1.4        # candidate pairs: centre distance < 1.4 (r_i + r_j)
  hyperstatic_factor: 1.4      # hyperstatic packs: all pairs closer than 1.4 (r_i + r_j) in contact
  hyperstatic_neighbour_factor: 1.8
  stop_rate: 0.01              # stop below 1 % accepted over the last `window` attempts
  window: 1000
  target: null                 # null: flat; or a histogram on equal bins of [0, pi/2]

dask:
  scheduler: null      # e.g. tcp://127.0.0.1:8786 to use an existing Dask cluster
