# The paper's ensemble sizes, a config file over config.yaml (its studies stay on):
#   snakemake --cores 2 --configfile workflow/configs/paper.yaml
# Sequential 512: 297 packs x 10 forcings = 2970 realisations per point (paper: 2970);
# lattices N=2340: 45 x 10 = 450 (paper: ~450); isotropic: 120 packs per size (paper: >= 100 for
# the moduli) x 20 forcings = 2400 realisations per size and experiment, enough for N_R up to 1024
# (the paper's noise function spans three decades). Estimated run time on 2 cores: 1-1.5 hours
# (from the per-pack times of the default sweep; dominated by jamming the isotropic packs and their
# rank-deficient response solves); the moduli rules of the other helpers come on top.
# Resolution: the default run (60 packs x 20 forcings) reports per row the packs its headline phi
# needs for a 3-degree error (angle table, phi_headline_packs_needed): 91-250 for the unresolved
# sequential rows at 20 forcings per pack. Measured with this file (angle table only, studies
# off): at 297 packs x 10 forcings, bidisperse 1.4-2.5, polydisperse 1.1-3.0, the diagonal,
# vertical and open kagome rows resolve (headline errors 0.4-2.5 deg); bidisperse 3.0 (+- 3.9),
# bidisperse 3.5 (+- 3.5), polydisperse 6.0 (+- 3.2) and kagome horizontal (+- 9.4) stay
# flagged unresolved, needing ~530, ~400, ~350 and ~530 packs at 10 forcings. The paper's own
# errors on those sequential rows are 4-5 deg. The sizes here stay the paper's.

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
    n_beads: [64, 128, 256, 512, 1024]

ensemble:
  packs: {sequential: 297, lattice: 45, isotropic: 120}
  forcings_per_pack: {sequential: 10, lattice: 10, isotropic: 20}
  max_failure_rate: 0.5

response:
  depth: 5.0           # depth of the response line below the forcing point
  bin_width: 0.5
  strip_height: 1.0
  surface_band: 2.0    # sequential/lattice forcing beads: within this of the local top surface
  floor_margin: 1.0    # ... and at least depth + floor_margin above the floor
  isotropic_floor_margin: 2.0   # isotropic forcing beads: at least depth + 2 above the floor
  cluster_max_beads: null       # null: ceil((k + 2) / 2) beads for k floppy modes (the paper's k + 2 forces)
  isotropic_n_splits: 25        # random splits per N_R of the noise function

moduli:
  bootstrap: 1000      # bootstrap resamples over packs for the power-law fits
  margin: 0.1          # fraction of L excluded at each side of the stress region

# Contact swaps: 40 packs x 20 forcings = 800 realisations per experiment (the paper gives no count).
contact_swaps:
  isotropic_point: isotropic/alpha1.4_N1024      # the largest isotropic point
  packs: 40
  forcings_per_pack: 20
  neighbour_factor: 1.4        # candidate pairs: centre distance < 1.4 (r_i + r_j)
  hyperstatic_factor: 1.4      # hyperstatic packs: all pairs closer than 1.4 (r_i + r_j) in contact
  hyperstatic_neighbour_factor: 1.8
  stop_rate: 0.01              # stop below 1 % accepted over the last `window` attempts
  window: 1000
  target: null                 # null: flat; or a histogram on equal bins of [0, pi/2]


# The null-stress test (issue 14): 40 forcings on each of the 297 sequential packs = 11,880
# realisations per experiment (paper: 12,474 for Fig. NullStress, 4,500 for Fig. PullAtAngle) and
# on each of the 120 isotropic packs of N = 512 = 4,800 with a ceiling (paper: 15,254 for Fig.
# HardTopContours); ~20x the default sweep's ~25 s of core time for these rules.
null_stress:
  forcings_per_pack: 40
  angles: [0, 15, 30, 45, 60]
  w_map: 1.0
  w_ratio: 4.0
  n_locations: 300
  bootstrap: 1000

# The studies' points where the paper sweep's N = 1024 changes them (config.yaml names the rest).
contact_angles:
  isotropic_point: isotropic/alpha1.4_N1024

spectrum:
  point: isotropic/alpha1.4_N1024                # 2N = 2048 rows: within the dense limit

annealing:
  points: [isotropic/alpha1.4_N64, isotropic/alpha1.4_N128, isotropic/alpha1.4_N256,
           isotropic/alpha1.4_N512, isotropic/alpha1.4_N1024]

dask:
  scheduler: null      # e.g. tcp://127.0.0.1:8786 to use an existing Dask cluster
  parallel_above_seconds: 60   # build/respond jobs estimated below this run serially, two side by side
