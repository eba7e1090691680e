# Snakemake's default profile for this workflow (read automatically; see README "Resuming").
# A job that was running when Snakemake died (killed, machine lost) is marked incomplete; with
# this setting a plain re-run repeats it instead of refusing with "incomplete files". The jobs
# themselves are safe to repeat: stores are written to a temporary sibling and renamed, and an
# ensemble build skips a complete store written for the same settings.
rerun-incomplete: true
