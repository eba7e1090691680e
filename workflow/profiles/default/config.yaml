# The workflow's default profile: Snakemake 9 uses profiles/default/ beside the Snakefile
# without being asked (the repository's profiles/ links to workflow/profiles/); opt out with
# --workflow-profile none. A job killed mid-way (Ctrl-C, a lost node) leaves an incomplete output
# that the next run re-makes instead of stopping with "IncompleteFilesException".
rerun-incomplete: true
