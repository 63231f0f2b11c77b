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

  # Protocol sensitivity (not in the default run; `snakemake protocol_table`):
  # the default protocol quenches once the pile has formed (about 25-30 time units).
  polydisperse_flat_long:
    # ten times more damped dynamics before the quench
    realizations: 40
    protocol: {settle_min_time: 280.0, settle_max_time: 300.0}
  polydisperse_flat_dynamics:
    # dynamics only, no quench: 1e-4 is what damped dynamics reaches in about
    # 1100 time units (40 s a packing); 1e-6 would take several times longer
    realizations: 40
    protocol: {quench: false, force_tol: 1.0e-4, max_time: 3000.0}

study: [polydisperse_flat, weakpoly_flat, weakpoly_curved]
protocol_comparison: [polydisperse_flat, polydisperse_flat_long, polydisperse_flat_dynamics]

figures:
  polydisperse: polydisperse_flat
  weakpoly_flat: weakpoly_flat
  weakpoly_curved: weakpoly_curved

workflow:
  batch_size: 20
