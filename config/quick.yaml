# A preview of the study: few realizations, same physics. Merges into config/config.yaml:
#   snakemake --configfile config/quick.yaml
# Outputs land in the same results/ folders as the full study.
scenarios:
  polydisperse_flat:
    realizations: 60
  weakpoly_flat:
    realizations: 24
  weakpoly_curved:
    realizations: 24
workflow:
  batch_size: 12
analysis:
  bootstrap_samples: 50
