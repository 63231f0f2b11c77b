# A preview of the study: few realizations, same physics. Merges into config/config.yaml:
#   snakemake --configfile config/quick.yaml
# Outputs land in the same results/ folders as the full study.
scenarios:
  polydisperse_flat:
    realizations: 12
  weakpoly_flat:
    realizations: 6
  weakpoly_curved:
    realizations: 6
workflow:
  batch_size: 6
analysis:
  bootstrap_samples: 50
