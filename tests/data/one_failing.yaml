# Two tiny scenarios, one that cannot converge (a FIRE budget of 5 steps), for the
# --keep-going test: the good one finishes, the failed seeds are listed at the end.
# Used with --configfile tests/data/one_failing.yaml --replace-workflow-config.
defaults:
  n_particles: 120
  width: 8.0
  protocol:
    settle_min_time: 2.0
scenarios:
  fine:
    realizations: 2
  stubborn:
    realizations: 3
    protocol: {max_quench_steps: 5}
study: [fine, stubborn]
analysis:
  bulk: [3, 8]
  near_bottom: [1, 2]
  bootstrap_samples: 10
workflow:
  batch_size: 2
