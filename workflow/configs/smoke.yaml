# A one-minute smoke run: one small point per pack family, a few packs each, the sweep's core
# only (no studies). Merged over config.yaml key by key, so every sweep list is given here.
#   snakemake --cores 2 --configfile workflow/configs/smoke.yaml
sweep:
  sequential:
    bidisperse_alpha: [1.4]
    polydisperse_alpha: []
    n_beads: [200]
  lattice:
    kind: [diagonal]
    n_beads: [300]
  isotropic:
    n_beads: [64]

studies: []

ensemble:
  packs: {sequential: 6, lattice: 4, isotropic: 8}
  forcings_per_pack: {sequential: 5, lattice: 5, isotropic: 5}
  # On free-top floor cuts of 64-bead packs many point loads need a larger cluster than the
  # cap allows; those realisations fail and are recorded, so accept up to 80 % of failures here.
  max_failure_rate: 0.8
