# The reference study (STUDY.md section 4) at full scale. Field reference: config/README.md.
defaults:
  n_particles: 1180
  width: 24.0
  radius: {min: 0.4, max: 0.6}
  deformation: 1.0e-3
  damping: 20.0
  bottom: {shape: flat}
  protocol:
    quench: true
    force_tol: 1.0e-9

scenarios:
  polydisperse_flat:
    realizations: 1100
    radius: {min: 0.4, max: 0.6}
  weakpoly_flat:
    realizations: 200
    radius: {min: 0.49, max: 0.51}
  weakpoly_curved:
    realizations: 200
    radius: {min: 0.49, max: 0.51}
    bottom: {shape: arcs, arc_radius: 20.0}

study: [polydisperse_flat, weakpoly_flat, weakpoly_curved]

figures:
  polydisperse: polydisperse_flat
  weakpoly_flat: weakpoly_flat
  weakpoly_curved: weakpoly_curved

workflow:
  batch_size: 20
