# Merged over the study's configuration by the slurm profile (`configfile: batch.yaml`):
# 100 packings per simulate job instead of the workstation's 20 (README "Running on a cluster").
# Given --configfile on the command line, list this file after yours to keep it.
workflow:
  batch_size: 100
