# isostatic workflow configuration: parsed strictly (YAML 1.2 numbers, no repeated keys, no
# aliases) and validated against workflow/schemas/config.schema.yaml (every key, its meaning
# and its default) before any job runs; unknown keys are errors. Lengths in mean bead diameters.
# A --configfile is merged over this file key by key (a list replaces a list, mappings merge), so
# a custom sweep there sets every list it does not want to []; with `studies: []` it runs the sweep
# only, else it names points of its own sweep in the study sections below.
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
    n_beads: [2340]   # requested; ids carry the built size (diagonal: 2346, open kagome: 2310)
  isotropic:
    alpha: [1.4]
    n_beads: [64, 128, 256, 512]

# The paper's argument besides the sweep's core (ensembles, responses, angle table, light cones,
# moduli fits and their figures). Opt-in benchmarks: speed_accuracy, ensemble_size, pack_building.
studies:
  - null_stress
  - contact_swaps
  - contact_angles
  - cluster_pull
  - annealing
  - null_space
  - density_of_states
  - relation

# Small ensembles for a quick full run (benchmarks/README.md, "Default run: cost per rule");
# workflow/configs/paper.yaml has the paper's ensemble sizes.
ensemble:
  packs: {sequential: 60, lattice: 20, isotropic: 30}
  forcings_per_pack: {sequential: 20, lattice: 20, isotropic: 20}
  max_failure_rate: 0.5

response:
  depth: 5.0           # depth of the response line below the forcing point
  depths: [3, 4, 5, 6, 7]   # lines whose cone peaks are fitted against depth (deeper ones merge)
  bin_width: 0.5
  strip_height: 1.0
  surface_band: 2.0    # sequential/lattice forcing beads: within this of the local top surface
  floor_margin: 1.0    # ... and at least depth + floor_margin above the floor
  isotropic_floor_margin: 2.0   # isotropic forcing beads: at least depth + 2 above the floor
  cluster_max_beads: null       # null: ceil((k + 2) / 2) beads for k floppy modes (the paper's k + 2 forces)
  isotropic_n_splits: 25        # random splits per N_R of the noise function
  solver: auto_lu               # sequential/lattice responses: LU accepted on its backward error where auto's rank rule refuses

moduli:
  bootstrap: 1000      # bootstrap resamples over packs for the power-law fits
  margin: 0.1          # fraction of L excluded at each side of the stress region

# The points each study uses (sweep point ids; the config check refuses one not in the sweep).
null_stress:
  sequential_point: sequential/bidisperse_alpha1.4_N512
  isotropic_point: isotropic/alpha1.4_N512       # the paper's N = 500

cluster_pull:
  point: isotropic/alpha1.4_N512                 # the paper's N = 512, k = 16

spectrum:
  point: isotropic/alpha1.4_N512                 # the largest with 2N within the dense limit

annealing:
  points: [isotropic/alpha1.4_N64, isotropic/alpha1.4_N128, isotropic/alpha1.4_N256,
           isotropic/alpha1.4_N512]

contact_angles:
  sequential_point: sequential/bidisperse_alpha1.4_N512
  isotropic_point: isotropic/alpha1.4_N512
  bidisperse_point: sequential/bidisperse_alpha3.5_N512   # the paper's very bidisperse packs
  kagome_points: [lattice/kagome_horizontal_beta0.2_N2340, lattice/kagome_vertical_beta0.2_N2340]

# Contact swaps (paper Sec. VI, Fig. FixContactAngles): a few packs of the sequential bidisperse 1.4
# point and of the largest isotropic point, swapped toward a flat / the sequential P(theta).
contact_swaps:
  sequential_point: sequential/bidisperse_alpha1.4_N512
  isotropic_point: isotropic/alpha1.4_N512
  packs: 6
  forcings_per_pack: 20
  neighbour_factor: 1.4        # candidate pairs: centre distance < 1.4 (r_i + r_j)
  hyperstatic_factor: 1.4      # hyperstatic packs: all pairs closer than 1.4 (r_i + r_j) in contact
  hyperstatic_neighbour_factor: 1.8
  stop_rate: 0.01              # stop below 1 % accepted over the last `window` attempts
  window: 1000
  target: null                 # null: flat; or a histogram on equal bins of [0, pi/2]

# Does phi follow <theta>? (docs/light_cones.md) Rhombic lattices with these bond angles, packs
# of swap_base swapped toward P(theta) centred at swap_targets, these sequential points and these
# lattice points (eta at every sweep point; a kagome lattice stays out of the phi-vs-<theta> fit).
relation:
  sequential_points: [sequential/bidisperse_alpha1.4_N512, sequential/bidisperse_alpha2.0_N512,
                      sequential/bidisperse_alpha2.5_N512, sequential/bidisperse_alpha3.0_N512,
                      sequential/bidisperse_alpha3.5_N512, sequential/polydisperse_alpha1.1_N512,
                      sequential/polydisperse_alpha2.0_N512, sequential/polydisperse_alpha3.0_N512,
                      sequential/polydisperse_alpha6.0_N512]
  lattice_points: [lattice/diagonal_beta0.2_N2346, lattice/kagome_horizontal_beta0.2_N2340,
                   lattice/kagome_vertical_beta0.2_N2340,
                   lattice/kagome_horizontal_open_beta0.2_N2310]
  bond_angles: [25, 30, 35, 45, 55, 60, 65]   # rhombic rows: <theta> over 25-65 deg
  swap_base: sequential/bidisperse_alpha1.4_N512
  swap_targets: [15, 75]

dask:
  scheduler: null      # e.g. tcp://127.0.0.1:8786 to use an existing Dask cluster
  parallel_above_seconds: 60   # build/respond jobs estimated below this run serially, two side by side
