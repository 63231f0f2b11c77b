"""The numbers of docs/figures.md#does-the-picture-hold-with-friction, from a sweep's stats.nc.

    python benchmarks/friction_answer.py friction_poly 0,0p01,0p1,0p3,0p5,1,10 [--results results]

For each point of the sweep (``{sweep}-mu_{label}``): per region (bottom layer, bulk)
rho_0..rho_2, <w^2> within height slices, mean n_c, z, the sliding fraction and the
mean mobilisation with their bootstrap errors; <w^2>_nc, the second moment of P_nc(w)
rescaled by its own mean (``p_w_nc_own``; the error propagated bin by bin, ignoring the
bins' correlation), for n_c = 1 and 2; and how well P(w) at mu is predicted from that
point's rho_nc with the frictionless point's P_nc(w): chi^2 over the bins against the
measured P(w), beside chi^2 of the frictionless P(w) itself (no change at all).  The bulk
<f^2> closes each point.
"""

from __future__ import annotations

import argparse

import numpy as np
import xarray as xr


def val(ds, var, **sel):
    """(value, bootstrap error) of ``var`` at ``sel``."""
    v = ds[var].sel(**sel)
    e = ds[var + "_error"].sel(**sel)
    return float(v), float(e)


def fmt(v, e):
    """value(error), to four decimals."""
    return f"{v:.4f}({e:.4f})"


def w2_own(ds, region, k):
    """<w^2> of P_k(w) rescaled by its own mean, and its error (bins independent)."""
    r = ds.sel(region=region, n_c=k)
    w = ds["w"].values
    b = ds["w_bounds"].values
    dw = b[:, 1] - b[:, 0]
    p = r["p_w_nc_own"].values
    pe = r["p_w_nc_own_error"].values
    ok = np.isfinite(p)
    m = np.sum(p[ok] * w[ok] ** 2 * dw[ok])
    e = np.sqrt(np.sum((pe[ok] * w[ok] ** 2 * dw[ok]) ** 2))
    return m, e


def predicted(ref, ds, region):
    """P(w) at ds's rho_nc with the reference's P_nc(w): chi2 per bin against the measured P(w)."""
    r0 = ref.sel(region=region)
    r = ds.sel(region=region)
    pred = np.zeros(ref.sizes["w"])
    var = np.zeros_like(pred)
    for k in ref["n_c"].values:
        rho = float(r["rho_nc"].sel(n_c=k))
        p = r0["p_w_nc"].sel(n_c=k).values
        pe = r0["p_w_nc_error"].sel(n_c=k).values
        p = np.nan_to_num(p)
        pe = np.nan_to_num(pe)
        pred += rho * p
        var += (rho * pe) ** 2
    meas = r["p_w"].values
    me = r["p_w_error"].values
    ok = np.isfinite(meas) & np.isfinite(me) & ((me > 0) | (var > 0))
    chi2 = np.sum((pred[ok] - meas[ok]) ** 2 / (var[ok] + me[ok] ** 2))
    n = int(ok.sum())
    # and the same with the reference's own rho (no change of the mix): how far P(w) moved
    pred0 = np.nan_to_num(r0["p_w"].values)
    v0 = np.nan_to_num(r0["p_w_error"].values) ** 2
    chi2_0 = np.sum((pred0[ok] - meas[ok]) ** 2 / (v0[ok] + me[ok] ** 2))
    return chi2, chi2_0, n


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("sweep")
    parser.add_argument("labels", help="the mu labels of the points, comma-separated (0 first)")
    parser.add_argument("--results", default="results")
    args = parser.parse_args()

    def st(name: str) -> xr.Dataset:
        return xr.open_dataset(f"{args.results}/{name}/stats.nc")

    ref = st(f"{args.sweep}-mu_0")
    print(f"== {args.sweep}")
    for mu in args.labels.split(","):
        ds = st(f"{args.sweep}-mu_{mu}")
        line = [f"mu {mu}:"]
        for reg in ("bottom_layer", "bulk"):
            if reg not in ds.region.values:
                continue
            rho = [fmt(*val(ds, "rho_nc", region=reg, n_c=k)) for k in (0, 1, 2)]
            line.append(
                f"{reg}: rho0-2 {' '.join(rho)} "
                f"<w2>_sliced {fmt(*val(ds, 'w2_sliced', region=reg))}"
                f" mean_nc {fmt(*val(ds, 'mean_nc', region=reg))}"
            )
            if "coordination_number" in ds:
                line.append(
                    f"z {fmt(*val(ds, 'coordination_number', region=reg))} slide "
                    f"{fmt(*val(ds, 'sliding_fraction', region=reg))} mob "
                    f"{fmt(*val(ds, 'mean_mobilisation', region=reg))}"
                )
            line.append(f"<w2>_own nc1 {fmt(*w2_own(ds, reg, 1))} nc2 {fmt(*w2_own(ds, reg, 2))}")
            if mu != "0":
                c, c0, n = predicted(ref, ds, reg)
                line.append(
                    f"P(w) from rho(mu) x P_nc(mu=0): chi2 {c:.1f}/{n}; "
                    f"unchanged P(w): chi2 {c0:.1f}/{n}"
                )
        line.append(f"bulk f2 {fmt(*val(ds, 'f2', force_set='bulk'))}")
        print("\n   ".join(line))


if __name__ == "__main__":
    main()
