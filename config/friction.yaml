# The frictional study: does the study's picture hold for frictional grains?
# Not part of the default run; merges into config/config.yaml (the bases are its scenarios):
#   snakemake --cores all sweeps --configfile config/friction.yaml
# Every sweep point has its own seeds (first + j count, j the point number), beyond the
# bases' seeds and those of config/sweeps.yaml, so no point shares a realization with
# another; mu = 0 is the frictionless model, on seeds of its own.
# The friction law and its fields: docs/model.md#friction; the protocol:
# docs/protocol.md#friction.
sweeps:
  # Coulomb's coefficient, the same for the pairs and the bottom; the polydisperse bulk
  # needs 200 packings a point, the weakly polydisperse bottom layers 100
  friction_poly:
    base: polydisperse_flat
    seeds: {first: 400000, count: 200}
    axes:
      friction.mu: [0, 0.01, 0.1, 0.3, 0.5, 1, 10]
  friction_weakflat:
    base: weakpoly_flat
    seeds: {first: 410000, count: 100}
    axes:
      friction.mu: [0, 0.01, 0.1, 0.3, 0.5, 1, 10]
  friction_weakcurved:
    base: weakpoly_curved
    seeds: {first: 420000, count: 100}
    axes:
      friction.mu: [0, 0.01, 0.1, 0.3, 0.5, 1, 10]

scenarios:
  # The frictional protocol at mu = 0.5 against a longer settling and a finer step
  # (`snakemake protocol_tables --configfile config/friction.yaml`), on shared seeds.
  polyfriction_flat:
    realizations: 100
    friction: {mu: 0.5}
  polyfriction_flat_long:
    # 280 time units of damped dynamics before the quench, 15 times the default
    realizations: 40
    friction: {mu: 0.5}
    protocol: {settle_min_time: 280.0, settle_max_time: 300.0}
  polyfriction_flat_fine:
    # a dynamics step a third of the default one or less
    realizations: 100
    friction: {mu: 0.5}
    protocol: {steps_per_collision: 30.0, steps_per_period: 20.0, dt_max: 1.0e-3}

protocol_comparisons:
  friction: [polyfriction_flat, polyfriction_flat_long, polyfriction_flat_fine]

# Figure 7 (`snakemake sweeps` makes it): P(w), its decomposition and P(f) from the first
# sweep at mu = 0 against `compared`; rho_nc, z and the sliding fraction of every sweep.
friction_figure:
  sweeps: [friction_poly, friction_weakflat, friction_weakcurved]
  compared: 0.5
