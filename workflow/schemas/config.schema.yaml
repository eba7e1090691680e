# JSON Schema (draft 2020-12) of the isostatic workflow configuration, written by hand.
#
# This file is the one source of every config key, its description and its default. The
# Snakefile applies it once with snakemake.utils.validate(config, schema, set_default=True)
# through isostatic.workflow.config.validate_config, which first runs jsonschema on the same
# schema for messages that name the key path and value
# ("sweep.sequential.bidisperse_alpha[0] = 0.5: must be >= 1"). Checks that relate two keys
# live in isostatic.workflow.config_checks. Every object forbids unknown keys.
#
# Defaults in nested objects: Snakemake's validate fills a missing key with its `default`, then
# validates (and so fills) inside it; a section given as {} or absent therefore gets all of its
# leaves' defaults. Sweep families have no default: an absent family is not swept.
#
# Upper bounds (issue 28.10). The rule: a bound is the value above which ONE job of that key on a
# 2-core laptop (24 GB) would take more than about a day or run out of memory, so no accepted
# value can run without bound; the cost estimate (isostatic.workflow.cost) then refuses a whole
# run above its own limit unless `allow_expensive: true`. From benchmarks/README.md: a jammed pack
# costs ~6 s (N / 1024)^1.95, so N = 65,536 is ~7 hours a pack (n_beads <= 65,536); radius
# ratios above 10 make the sequential builder's minimum width and the jammed builder's
# neighbour lists blow up (alpha <= 10); bootstrap resamples, splits and forcings are linear
# costs of milliseconds each (<= 100,000 resamples, <= 10,000 splits or forcings per pack);
# packs per point <= 100,000; lengths (mean bead diameters) <= 1,000 (a 65,536-bead pack is
# 256 wide); list lengths <= 100 (each entry is a sweep point or a job's loop).
$schema: https://json-schema.org/draft/2020-12/schema
title: isostatic workflow configuration
type: object
additionalProperties: false
required: [seed, sweep]

$defs:
  alpha: {type: number, minimum: 1, maximum: 10, description: "radius ratio large : small"}
  n_beads: {type: integer, minimum: 1, maximum: 65536, description: number of beads}
  point_id:
    type: [string, "null"]
    description: a sweep point id (family/point, as listed at the start of a run)
  study_length: {type: number, exclusiveMinimum: 0, maximum: 1000, description: a length in mean diameters}
  count: {type: integer, minimum: 1, maximum: 10000, description: a count of packs, loads or draws}

properties:
  seed:
    type: integer
    minimum: 0
    maximum: 9223372036854775807
    description: config seed; every pack's generator derives from it

  # ------------------------------------------------------------------------------ the sweep
  sweep:
    type: object
    description: pack families and the parameter values to sweep (one store each)
    additionalProperties: false
    properties:
      sequential:
        type: object
        description: sequential (deposition) packs, paper Sec. III
        additionalProperties: false
        properties:
          bidisperse_alpha:
            type: array
            items: {$ref: "#/$defs/alpha"}
            uniqueItems: true
            maxItems: 100
            default: []
            description: bidisperse radius ratios
          polydisperse_alpha:
            type: array
            items: {$ref: "#/$defs/alpha"}
            uniqueItems: true
            maxItems: 100
            default: []
            description: "polydisperse: radii uniform in [R, alpha R]"
          n_beads:
            type: array
            items: {$ref: "#/$defs/n_beads"}
            uniqueItems: true
            maxItems: 100
            default: [512]
            description: pack sizes
          width:
            type: [number, "null"]
            exclusiveMinimum: 0
            maximum: 65536
            default: null
            description: >-
              pack width in mean diameters; null: max(sqrt(n_beads), the builder's minimum
              width for alpha). An explicit width is part of the point id (..._W30.0)
          placement:
            enum: [anywhere, from_above]
            default: anywhere
            description: >-
              where a bead may go: 'anywhere' (the lowest stable two-contact position in the
              pack, the paper's wording) or 'from_above' (only positions reachable by a vertical
              drop); a non-default value is part of the point id
          floor:
            enum: [drawn, bumpy, flat]
            default: drawn
            description: >-
              floor beads: 'drawn' (radii from the pack's own size distribution, an irregular
              floor that does not template order), 'bumpy' (diameter 1, jittered heights) or
              'flat'; a non-default value is part of the point id
      lattice:
        type: object
        description: perturbed isostatic lattices, paper Sec. VI
        additionalProperties: false
        properties:
          kind:
            type: array
            items: {enum: [diagonal, kagome_horizontal, kagome_vertical, kagome_horizontal_open]}
            uniqueItems: true
            default: [diagonal, kagome_horizontal, kagome_vertical, kagome_horizontal_open]
            description: lattice kinds
          beta:
            type: array
            # At beta = 1 the Gaussian displacement of a bead is as large as its radius: above,
            # bonds of length 2R reverse and the lattice is no longer the paper's.
            items: {type: number, minimum: 0, maximum: 1}
            uniqueItems: true
            maxItems: 100
            default: [0.2]
            description: position noise, in bead radii (0 to 1)
          n_beads:
            type: array
            items: {$ref: "#/$defs/n_beads"}
            uniqueItems: true
            maxItems: 100
            default: [2340]
            description: >-
              requested pack sizes (the builder's argument); the point id carries the number of
              free beads the builder makes of it (2340 -> 2346 for the diagonal lattice)
      isotropic:
        type: object
        description: jammed periodic (isotropic) packs, paper Sec. IV
        additionalProperties: false
        properties:
          alpha:
            type: array
            items: {$ref: "#/$defs/alpha"}
            uniqueItems: true
            maxItems: 100
            default: [1.4]
            description: bidisperse radius ratios
          n_beads:
            type: array
            items: {$ref: "#/$defs/n_beads"}
            uniqueItems: true
            maxItems: 100
            default: [256]
            description: pack sizes (the jammed builder needs at least 16)

  # ------------------------------------------------------------------------------ what runs
  studies:
    type: array
    uniqueItems: true
    default: []
    description: >-
      the studies run besides the sweep's core (ensembles, responses, the angle table, light
      cones, response maps, hard-top figures, the noise function, moduli fits). Each study names
      its points in its own section; [] runs the sweep only. Benchmark studies (speed_accuracy,
      ensemble_size, pack_building) are opt-in
    items:
      enum:
        - null_stress        # Figs. PullAtAngle, HardTopContours, NullStress (needs the moduli)
        - contact_swaps      # Fig. FixContactAngles
        - contact_angles     # Figs. PeakedPofTheta, VeryBidisperseAngles, KagomeAngles
        - cluster_pull       # Fig. ClusterPull
        - annealing          # annealed floors, Sec. IV.C
        - null_space         # Figs. HyperstaticNullVectors, NumberNullVectors
        - density_of_states  # Figs. HardTopDoS, CompareDensityOfStates
        - relation           # phi vs <theta> over 25-65 degrees (rhombic, swapped, sequential)
        - speed_accuracy     # benchmark: solvers and null-space counts
        - ensemble_size      # benchmark: light-cone error against realisations
        - pack_building      # benchmark: jammed-pack minimiser settings

  allow_expensive:
    type: boolean
    default: false
    description: >-
      run even when the cost estimate exceeds isostatic.workflow.cost.REFUSE_CORE_HOURS
      (without it such a run is refused before any job)

  provenance:
    type: object
    additionalProperties: false
    default: {}
    description: how results record the code that made them
    properties:
      code:
        type: string
        minLength: 1
        maxLength: 200
        default: auto
        description: >-
          'auto': a content hash of the library and experiments source
          (src/isostatic/**/*.py except workflow/ and plotting/) is part of every job's params
          and of the point stamps, so a library edit re-runs every job; any other string pins the
          code version (e.g. the hash printed by the last run) for cosmetic edits that cannot
          change a result

  # ------------------------------------------------------------------------------ the core
  ensemble:
    type: object
    description: ensemble sizes
    additionalProperties: false
    default: {}
    properties:
      packs:
        type: object
        description: packs per sweep point
        additionalProperties: false
        default: {}
        properties:
          sequential: {type: integer, minimum: 1, maximum: 100000, default: 20, description: sequential packs per point}
          lattice: {type: integer, minimum: 1, maximum: 100000, default: 10, description: lattice packs per point}
          isotropic: {type: integer, minimum: 1, maximum: 100000, default: 20, description: isotropic packs per point}
      forcings_per_pack:
        type: object
        description: point forcings per pack
        additionalProperties: false
        default: {}
        properties:
          sequential: {type: integer, minimum: 1, maximum: 10000, default: 10, description: forcings per sequential pack}
          lattice: {type: integer, minimum: 1, maximum: 10000, default: 20, description: forcings per lattice pack}
          isotropic: {type: integer, minimum: 1, maximum: 10000, default: 5, description: forcings per isotropic pack}
      max_failure_rate:
        type: number
        minimum: 0
        maximum: 1
        default: 0.5
        description: largest tolerated fraction of failed packs per sweep point

  response:
    type: object
    description: response measurement (lengths in mean bead diameters)
    additionalProperties: false
    default: {}
    properties:
      depth:
        type: number
        exclusiveMinimum: 0
        maximum: 1000
        default: 5.0
        description: depth below the forcing point of the response line
      depths:
        type: array
        items: {type: number, exclusiveMinimum: 0, maximum: 1000}
        uniqueItems: true
        maxItems: 100
        default: [3.0, 4.0, 5.0, 6.0, 7.0]
        description: >-
          depths of the extra response lines whose light-cone peaks are fitted against depth
          (sequential and lattice packs; the headline phi's depth fit and the relation study);
          [] for none. Deeper lines pull the fitted peaks of sequential packs inward as the two
          peaks broaden and merge (docs/light_cones.md), so the default stops at 7
      bin_width:
        type: number
        exclusiveMinimum: 0
        maximum: 1000
        default: 0.5
        description: horizontal bin width of response profiles
      strip_height:
        type: number
        exclusiveMinimum: 0
        maximum: 1000
        default: 1.0
        description: height of the strip that contacts are collected from
      surface_band:
        type: number
        minimum: 0
        maximum: 1000
        default: 2.0
        description: >-
          sequential and lattice packs: forcing beads lie within this distance below the local
          top surface
      floor_margin:
        type: number
        minimum: 0
        maximum: 1000
        default: 1.0
        description: >-
          sequential and lattice packs: forcing beads lie at least depth + floor_margin above
          the floor
      isotropic_floor_margin:
        type: number
        minimum: 0
        maximum: 1000
        default: 2.0
        description: >-
          isotropic packs: forcing beads lie at least depth + isotropic_floor_margin above the
          floor (and in the upper half of the pack)
      cluster_max_beads:
        type: [integer, "null"]
        minimum: 1
        maximum: 65536
        default: null
        description: >-
          isotropic packs: largest cluster a point force may be spread over (cluster_force);
          null: the paper's ceil((k + 2) / 2) beads (k + 2 force components, k = dim null M^T)
      solver:
        enum: [auto_lu, auto, lu]
        default: auto_lu
        description: >-
          force solver of the sequential and lattice response jobs: auto_lu (as auto, but a
          square M whose LU exists keeps it however ill-conditioned, each load accepted on its
          backward error and reported as "lu (ill-conditioned)": strongly disordered lattices,
          beta 0.5-1, and tall sequential packs), auto (the package's rank rule: loads along
          singular values below 1e-10 s_max are refused) or lu (always the LU of a square M).
          Isotropic packs always use auto
      isotropic_n_splits:
        type: integer
        minimum: 2
        maximum: 10000
        default: 25
        description: random splits per N_R for the noise function c(N_R) and its error bars

  moduli:
    type: object
    description: effective moduli of isotropic packs (paper Sec. V.A)
    additionalProperties: false
    default: {}
    properties:
      bootstrap:
        type: integer
        minimum: 1
        maximum: 100000
        default: 1000
        description: bootstrap resamples over packs for the power-law fit errors
      margin:
        type: number
        minimum: 0
        exclusiveMaximum: 0.5
        default: 0.1
        description: >-
          fraction of the width L excluded at each side of the stress averaging region
          (paper: L/10)

  dask:
    type: object
    description: parallel execution inside a job
    additionalProperties: false
    default: {}
    properties:
      scheduler:
        type: [string, "null"]
        pattern: "^[a-z][a-z0-9+]*://\\S+$"
        default: null
        description: >-
          address of an existing Dask scheduler (e.g. tcp://host:8786); null: a local cluster
          sized from the rule's threads
      parallel_above_seconds:
        type: number
        minimum: 0
        maximum: 86400
        default: 60
        description: >-
          a build or response job whose estimated serial time (isostatic.workflow.cost) is
          below this many core seconds runs serially in one process and lets Snakemake run
          another job beside it (a local Dask cluster costs ~10 core seconds to start); above
          it, the job takes every core of --cores and runs its packs on Dask workers

  # ------------------------------------------------------------------------------ studies
  # Each section below configures one entry of `studies`; the points it uses are named here
  # (config_checks refuses a name that is not a sweep point of the right family).
  null_space:
    type: object
    description: >-
      study null_space: null-space statistics of straight floors of every isotropic point
      (paper Figs. HyperstaticNullVectors, NumberNullVectors; Appendix B)
    additionalProperties: false
    default: {}
    properties:
      spacing:
        type: number
        exclusiveMinimum: 0
        maximum: 1000
        default: 2.0
        description: distance between floor heights in mean diameters (paper 2)
      max_packs:
        type: integer
        minimum: 1
        maximum: 100000
        default: 30
        description: >-
          at most this many packs per size (the statistics converge long before the paper's
          ensemble sizes)

  cluster_pull:
    type: object
    description: >-
      study cluster_pull: one cluster pull drawn like the paper's Fig. ClusterPull, and the
      cluster sizes and point projections of every isotropic floor response store (Sec. IV.B)
    additionalProperties: false
    default: {}
    properties:
      point:
        $ref: "#/$defs/point_id"
        default: null
        description: the isotropic point of the drawn pack (paper N = 512)
      null_space:
        type: integer
        minimum: 0
        maximum: 10000
        default: 16
        description: >-
          wanted k = dim null M^T of the drawn floor cut (free top; paper 16); the scanned cut
          with k nearest this is drawn
      packs:
        $ref: "#/$defs/count"
        default: 10
        description: packs scanned for that k (store order), each cut at every height_step
      height_step:
        $ref: "#/$defs/study_length"
        default: 2.0
        description: "floor heights scanned: 0, height_step, 2 height_step, ... below L_y"
      require_cluster:
        type: boolean
        default: true
        description: >-
          force the candidate bead nearest the middle of the forcing band whose point force is
          not balanceable alone (a real cluster, as in the figure); false: the nearest candidate
          whatever it needs

  spectrum:
    type: object
    description: study density_of_states (paper Figs. HardTopDoS, CompareDensityOfStates)
    additionalProperties: false
    default: {}
    properties:
      point:
        $ref: "#/$defs/point_id"
        default: null
        description: "the isotropic point whose spectra are computed (dense SVDs: 2N at most 4,000 rows)"
      packs:
        $ref: "#/$defs/count"
        default: 10
        description: packs of that point whose spectra are computed (dense SVD each)

  speed_accuracy:
    type: object
    description: >-
      studies speed_accuracy, ensemble_size and pack_building (benchmarks: solvers, ensemble
      size, pack building)
    additionalProperties: false
    default: {}
    properties:
      n_loads:
        $ref: "#/$defs/count"
        default: 10
        description: "solver study: point loads per network"
      sizes:
        type: array
        items: {type: integer, minimum: 16, maximum: 65536}
        uniqueItems: true
        maxItems: 100
        default: [250, 1000, 2000]
        description: "solver study: network sizes (beads) per family"
      ensemble_draws:
        $ref: "#/$defs/count"
        default: 6
        description: "ensemble-size study: random subsets per size"
      ensemble_bootstrap:
        type: integer
        minimum: 1
        maximum: 100000
        default: 100
        description: "ensemble-size study: bootstrap resamples per subset"
      ensemble_targets:
        type: array
        items: {type: number, exclusiveMinimum: 0, maximum: 90}
        uniqueItems: true
        maxItems: 100
        default: [0.5, 1.0, 2.0, 5.0]
        description: "ensemble-size study: light-cone errors (degrees) to extrapolate to"
      pack_building_sizes:
        type: array
        items: {type: integer, minimum: 16, maximum: 65536}
        uniqueItems: true
        maxItems: 100
        default: [64, 128]
        description: "pack-building study: jammed pack sizes"
      pack_building_packs:
        $ref: "#/$defs/count"
        default: 12
        description: "pack-building study: packs per size and setting"
      pack_building_alpha:
        $ref: "#/$defs/alpha"
        default: 1.4
        description: "pack-building study: bidisperse radius ratio"
      force_tols:
        type: array
        items: {type: number, exclusiveMinimum: 0, maximum: 1}
        uniqueItems: true
        maxItems: 100
        default: [1.0e-8, 1.0e-10, 1.0e-12, 1.0e-13, 1.0e-14]
        description: "pack-building study: FIRE force tolerances scanned"
      dphi_mins:
        type: array
        items: {type: number, exclusiveMinimum: 0, maximum: 1}
        uniqueItems: true
        maxItems: 100
        default: [1.0e-4, 1.0e-6, 1.0e-8, 1.0e-10, 1.0e-12]
        description: "pack-building study: smallest packing-fraction steps scanned"

  contact_swaps:
    type: object
    description: >-
      study contact_swaps (paper Sec. VI, Fig. FixContactAngles): swap contacts of a few packs
      toward a flat / the sequential P(theta) and measure their responses
    additionalProperties: false
    default: {}
    properties:
      sequential_point:
        $ref: "#/$defs/point_id"
        default: null
        description: the sequential point to swap (paper bidisperse alpha 1.4)
      isotropic_point:
        $ref: "#/$defs/point_id"
        default: null
        description: the isotropic point to swap; null runs the sequential experiments only
      packs:
        $ref: "#/$defs/count"
        default: 6
        description: packs per experiment (the first ones of each ensemble)
      forcings_per_pack:
        $ref: "#/$defs/count"
        default: 20
        description: point forcings per pack (the same beads in every variant)
      bins:
        type: integer
        minimum: 2
        maximum: 3600
        default: 45
        description: bins of the folded P(theta) on [0, pi/2] (45 bins of 2 degrees)
      target:
        type: [array, "null"]
        items: {type: number, minimum: 0, maximum: 1.0e+6}
        minItems: 2
        maxItems: 3600
        default: null
        description: >-
          first-stage target of the sequential packs: a histogram on equal bins of [0, pi/2]
          (any scale; its length sets the bins); null: flat
      neighbour_factor:
        type: number
        minimum: 1
        maximum: 3
        default: 1.4
        description: "candidate pairs: centre distance < factor (r_i + r_j)"
      hyperstatic_factor:
        type: number
        minimum: 1
        maximum: 3
        default: 1.4
        description: "hyperstatic packs: contacts between all pairs closer than factor (r_i + r_j)"
      hyperstatic_neighbour_factor:
        type: number
        minimum: 1
        maximum: 3
        default: 1.8
        description: >-
          candidate pairs of the hyperstatic packs' swaps (above hyperstatic_factor, else no
          pair is free)
      stop_rate:
        type: number
        exclusiveMinimum: 0
        maximum: 1
        default: 0.01
        description: >-
          stop when fewer than this fraction of the last window attempts was accepted (paper 1 %)
      window:
        type: integer
        minimum: 1
        maximum: 1000000
        default: 1000
        description: attempts over which the acceptance rate is measured
      max_attempts:
        type: integer
        minimum: 1
        maximum: 10000000
        default: 200000
        description: hard cap on attempted moves per swap run

  contact_angles:
    type: object
    description: >-
      study contact_angles: contact-angle figures (paper Figs. PeakedPofTheta,
      VeryBidisperseAngles, KagomeAngles)
    additionalProperties: false
    default: {}
    properties:
      sequential_point:
        $ref: "#/$defs/point_id"
        default: null
        description: the sequential point of Fig. PeakedPofTheta (paper bidisperse alpha 1.4)
      isotropic_point:
        $ref: "#/$defs/point_id"
        default: null
        description: the isotropic point compared with it (null for none)
      bidisperse_point:
        $ref: "#/$defs/point_id"
        default: null
        description: the very bidisperse point of Fig. VeryBidisperseAngles (paper alpha 3.5; null for none)
      kagome_points:
        type: array
        items: {type: string}
        uniqueItems: true
        maxItems: 100
        default: []
        description: lattice points of Fig. KagomeAngles (their response stores are read too)

  annealing:
    type: object
    description: study annealing (annealed floors of isotropic packs, paper Sec. IV.C, App. B)
    additionalProperties: false
    default: {}
    properties:
      points:
        type: array
        items: {type: string}
        uniqueItems: true
        maxItems: 100
        default: []
        description: the isotropic points whose packs are annealed
      packs:
        $ref: "#/$defs/count"
        default: 3
        description: packs per isotropic point (the first ones of the store)
      steps:
        type: integer
        minimum: 1
        maximum: 1000000
        default: 400
        description: >-
          annealing steps per start (paper of order 10^3; with the structural energy most zero
          floors come within 400, issue 12)
      energy:
        enum: [structural, exact]
        default: structural
        description: >-
          annealing energy: structural = n - structural rank of M (a matching; equal to dim
          null M on every floor measured, 10-20x cheaper, no tolerance); exact = dim null M by
          the rank rule (ambiguous floors counted high)
      repeats:
        type: integer
        minimum: 1
        maximum: 1000
        default: 2
        description: independent runs (own seeds) from every start height
      start_spacing:
        type: [number, "null"]
        exclusiveMinimum: 0
        maximum: 1000
        default: 2.0
        description: "start heights every start_spacing mean diameters up the box; null: height_fractions"
      max_starts:
        type: [integer, "null"]
        minimum: 1
        maximum: 10000
        default: null
        description: "at most this many starts per pack, evenly spread (null: all)"
      height_fractions:
        type: array
        items: {type: number, minimum: 0, exclusiveMaximum: 1}
        uniqueItems: true
        maxItems: 100
        default: [0.0, 0.25, 0.5, 0.75]
        description: start heights as fractions of L_y (when start_spacing is null)
      n_reference:
        $ref: "#/$defs/count"
        default: 3
        description: sequential reference packs per size for the eigenvalue criterion of the chosen floor
      band_half_width:
        type: number
        exclusiveMinimum: 0
        maximum: 100
        default: 2.5
        description: half width (mean diameters) of the null-count band that follows a floor
      max_span:
        type: integer
        minimum: 2
        maximum: 1000
        default: 8
        description: a move rewires at most this many floor steps
      jitter:
        type: number
        minimum: 0
        maximum: 10
        default: 0.2
        description: random-metric jitter of the detours (0 the shortest detour, the paper; 0.2 measured in issue 12)
      temperature:
        type: number
        exclusiveMinimum: 0
        maximum: 1000000
        default: 1.0
        description: T0 of the schedule (null vectors)
      schedule:
        enum: [log, constant]
        default: log
        description: "log: T0 / ln(t + 1) (the paper); constant: T0"
      restart_after:
        type: [integer, "null"]
        minimum: 1
        maximum: 1000000
        default: 150
        description: >-
          return to the best floor and restart the schedule after this many steps without
          improvement (null: never)
      local_detours:
        type: boolean
        default: false
        description: search detours in the band of the current floor first
      aim:
        type: number
        minimum: 0
        maximum: 1
        default: 0.0
        description: >-
          probability that a move is centred where the floor's null vectors live (0 uniform,
          the paper)
      stop_after_zero:
        type: [integer, "null"]
        minimum: 0
        maximum: 1000000
        default: 100
        description: >-
          end a start this many steps after its first zero-null floor (null: run every step,
          the paper)
      forcings_per_floor:
        type: integer
        minimum: 0
        maximum: 10000
        default: 10
        description: >-
          point (cluster) forces on each chosen annealed floor and on the straight floor of the
          same pack (0: no responses)

  relation:
    type: object
    description: >-
      study relation: does the light-cone angle follow the mean contact angle? Rhombic lattices
      whose bond angle sets <theta>, packs of one sequential point swapped toward P(theta)
      targets at other angles, and the sequential and lattice points named here; every phi
      estimator per row and the fits phi = a + b <theta> (isostatic.experiments.relation_study,
      docs/light_cones.md)
    additionalProperties: false
    default: {}
    properties:
      sequential_points:
        type: array
        items: {$ref: "#/$defs/point_id"}
        uniqueItems: true
        maxItems: 100
        default: []
        description: sequential sweep points whose ensembles are rows of the relation
      lattice_points:
        type: array
        items: {$ref: "#/$defs/point_id"}
        uniqueItems: true
        maxItems: 100
        default: []
        description: >-
          lattice sweep points whose rows join the relation: phi is the angle table's headline
          phi of their response store, eta is measured on the same realisations (solved again
          with their forces kept); only a lattice whose angle window keeps every bond (diagonal)
          enters the phi-vs-<theta> fit, a kagome lattice's windowed <theta> does not
      bond_angles:
        type: array
        items: {type: number, minimum: 10, maximum: 80}
        uniqueItems: true
        maxItems: 50
        default: [25, 30, 35, 45, 55, 60, 65]
        description: bond angles (degrees from the vertical) of the rhombic-lattice rows
      lattice_beta:
        type: number
        minimum: 0
        maximum: 1
        default: 0.2
        description: disorder of the rhombic lattices (bead radii)
      lattice_n_beads:
        $ref: "#/$defs/n_beads"
        default: 1000
        description: free beads of each rhombic lattice (the box is widened for the cones)
      lattice_packs:
        $ref: "#/$defs/count"
        default: 4
        description: packs of each rhombic-lattice row
      swap_targets:
        type: array
        items: {type: number, minimum: 0, maximum: 90}
        uniqueItems: true
        maxItems: 20
        default: [15, 75]
        description: >-
          centres (degrees) of the Gaussian P(theta) targets (8 degrees wide) the swapped rows
          are moved toward
      swap_base:
        $ref: "#/$defs/point_id"
        default: null
        description: the sequential point whose packs are swapped (null with no swap targets)
      swap_packs:
        $ref: "#/$defs/count"
        default: 4
        description: packs of swap_base swapped per target (the first ones)
      swap_neighbours:
        type: number
        minimum: 1
        maximum: 4
        default: 2.0
        description: candidate pairs of the swaps, centre distance below this times r_i + r_j
      theta_reading:
        enum: [large_downward, all_contacts, all_downward]
        default: large_downward
        description: >-
          reading of <theta>: contacts going down from large beads (the package's reading of
          the paper's rule; every downward contact for equal radii), all contacts, or all
          downward contacts (docs/light_cones.md)
      n_resamples:
        type: integer
        minimum: 2
        maximum: 100000
        default: 100
        description: bootstrap resamples over packs of every row

  null_stress:
    type: object
    description: >-
      study null_stress (issue 14; paper Sec. III Fig. PullAtAngle, Sec. V Figs. HardTopContours
      and NullStress, the uniform load of Head et al.)
    additionalProperties: false
    default: {}
    properties:
      sequential_point:
        $ref: "#/$defs/point_id"
        default: null
        description: the sequential point (paper bidisperse alpha 1.4)
      isotropic_point:
        $ref: "#/$defs/point_id"
        default: null
        description: the isotropic point (paper N = 500); null runs the pull at an angle only
      packs:
        type: [integer, "null"]
        minimum: 1
        maximum: 100000
        default: null
        description: "packs used per point (the first ones of each store); null: all"
      forcings_per_pack:
        $ref: "#/$defs/count"
        default: 10
        description: >-
          point forcings per pack and experiment (realisations per point = packs x
          forcings_per_pack)
      angles:
        type: array
        items: {type: number, minimum: -90, maximum: 90}
        uniqueItems: true
        maxItems: 181
        default: [0.0, 15.0, 30.0, 45.0, 60.0]
        description: force directions in degrees from -y toward +x (pull at angle and uniform load)
      w_map:
        type: number
        exclusiveMinimum: 0
        maximum: 100
        default: 1.0
        description: coarse-graining radius w of the stress maps (mean diameters)
      w_ratio:
        type: number
        exclusiveMinimum: 0
        maximum: 100
        default: 4.0
        description: coarse-graining radius w of the stress ratios (paper 4 d)
      n_locations:
        type: integer
        minimum: 3
        maximum: 100000
        default: 300
        description: random locations of the stress-ratio scatter per system
      grid_spacing:
        type: number
        # Below 0.01 d the maps hold ~10^4 points per unit area: memory, not resolution.
        minimum: 0.01
        maximum: 100
        default: 0.5
        description: spacing of the stress-map grid (mean diameters)
      forcing_band:
        type: number
        exclusiveMinimum: 0
        maximum: 1000
        default: 1.0
        description: >-
          packs with a ceiling are forced at free beads within this of mid-height between floor
          and ceiling (the source in the centre)
      load_width:
        type: number
        exclusiveMinimum: 0
        maximum: 100
        default: 0.5
        description: "elastic strip: standard deviation of the Gaussian line load (a bead radius)"
      min_sigma_yy_fraction:
        type: number
        minimum: 0
        exclusiveMaximum: 1
        default: 0.01
        description: >-
          scatter: drop locations with |sigma_yy| below this fraction of the largest (the paper
          drops them from its figure)
      branch_min_sigma_yy_fraction:
        type: number
        minimum: 0
        exclusiveMaximum: 1
        default: 0.001
        description: >-
          zero-shear branches: the same threshold for the branch count (the ~10 branch lives
          where sigma_yy is small)
      zero_shear_tol:
        type: number
        exclusiveMinimum: 0
        maximum: 10
        default: 0.05
        description: zero-shear window on |sigma_xy / sigma_yy| for the branches
      uniform_margin:
        type: number
        minimum: 0
        maximum: 1000
        default: 4.0
        description: "uniform load: the bulk region keeps this distance from the floor and top lines"
      bootstrap:
        type: integer
        minimum: 2
        maximum: 100000
        default: 200
        description: bootstrap resamples over packs (peak positions, eta)
      min_sigma_yy_z:
        type: number
        minimum: 0
        maximum: 100
        default: 3.0
        description: >-
          pack scatters: also drop locations where |sigma_yy| is below this many standard
          errors (bootstrap over packs): there the ratios are noise
      peak_smoothing:
        type: number
        minimum: 0
        maximum: 100
        default: 1.0
        description: >-
          pull at angle: Gaussian smoothing (standard deviation, mean diameters) of the mean G_y
          before the cone maxima are located; 0: none
      peak_window:
        type: number
        minimum: 0
        maximum: 100
        default: 1.0
        description: >-
          pull at angle: cone maxima are looked for at |x| > peak_window (mean diameters) from
          the forcing bead
