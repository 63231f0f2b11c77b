# A tiny study for the end-to-end test: small packings, every stage and figure.
# Used with --configfile tests/data/tiny.yaml --replace-workflow-config.
defaults:
  n_particles: 120
  width: 8.0
  radius: {min: 0.4, max: 0.6}
  protocol:
    settle_min_time: 2.0
scenarios:
  polydisperse_flat:
    realizations: 3
  weakpoly_flat:
    realizations: 2
    radius: {min: 0.49, max: 0.51}
  weakpoly_curved:
    realizations: 2
    radius: {min: 0.49, max: 0.51}
    bottom: {shape: arcs, arc_radius: 8.0}
  weakpoly_cusps:
    realizations: 2
    radius: {min: 0.49, max: 0.51}
    bottom:
      shape: arcs
      arcs: [{radius: 8.0, sense: convex, span: 4.0}, {radius: 8.0, sense: convex, span: 4.0}]
study: [polydisperse_flat, weakpoly_flat, weakpoly_curved]
experiments:
  boundaries: [weakpoly_flat, weakpoly_curved, weakpoly_cusps]
  hardness: [polydisperse_flat, weakpoly_flat]
figures:
  polydisperse: polydisperse_flat
  weakpoly_flat: weakpoly_flat
  weakpoly_curved: weakpoly_curved
analysis:
  bulk: [3, 8]
  near_bottom: [1, 2]
  bootstrap_samples: 10
workflow:
  batch_size: 2
