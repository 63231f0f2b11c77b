# Stage 3: every figure of the study, from analysis outputs only.


def figure_inputs(role_names):
    """stats.nc and example.nc of the scenarios that play the given figure roles."""

    def inputs(wildcards):
        names = [FIGURES[role] for role in role_names]
        return {
            "stats": [f"results/{n}/stats.nc" for n in names],
            "example": [f"results/{n}/example.nc" for n in names],
        }

    return inputs


for _fig, _roles in [
    ("fig1", ["polydisperse"]),
    ("fig2", ["polydisperse"]),
    ("fig3", ["polydisperse"]),
    ("fig4", ["weakpoly_flat", "weakpoly_curved"]),
]:

    rule:
        name:
            _fig
        input:
            unpack(figure_inputs(_roles)),
        output:
            pdf=f"results/figures/{_fig}.pdf",
            png=report(
                f"results/figures/{_fig}.png",
                caption=f"../report/{_fig}.rst",
                category="Figures",
            ),
        params:
            figure=_fig,
            roles=_roles,
        log:
            f"results/logs/figures/{_fig}.log",
        conda:
            ENV
        script:
            "../scripts/figure.py"
