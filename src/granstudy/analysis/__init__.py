"""The analysis layer: Dataset -> Dataset statistics of the packings (docs/quantities.md).

Modules, one concept each:

- :mod:`.merge`          all realizations of a scenario in one Dataset (``contacts.nc``)
- :mod:`.weights`        weights W, n_c, bottom layer and classes; contact angles and classes
- :mod:`.friction`       frictional contacts: rattlers and z, mobilisation, the normal direction
- :mod:`.friction_stats` the per-region statistics of frictional packings in ``stats.nc``
- :mod:`.distributions`  histograms, moments and fractions with bootstrap errors
- :mod:`.prediction`     the prediction of P(f_z) from P(f) for uniform, independent angles
- :mod:`.params`         :class:`AnalysisParams`, the configuration's ``analysis`` section
- :mod:`.regions`        the particle regions and contact sets the statistics are taken over
- :mod:`.stats`          :func:`compute_stats` (``stats.nc``)
- :mod:`.tables`         rho_nc and protocol-comparison tables across scenarios
- :mod:`.summary`        a parameter study's summary across its points (``summary.nc``)

Only :func:`merge_files` touches files; everything else maps Datasets to Datasets (the
contract of ``contacts.nc`` and its reader, :func:`granstudy.dataset.open_merged`, live
beside the packing contract in :mod:`granstudy.dataset`).
"""

from .distributions import Bootstrap, Histogram
from .errors import AnalysisError
from .merge import merge_files, merge_packings
from .params import AnalysisParams
from .prediction import predict_fz
from .stats import compute_stats
from .tables import comparison_table, protocol_comparison, rho_nc_table
from .weights import (
    BOTTOM_CLASSES,
    CONTACT_CLASSES,
    NOT_BOTTOM,
    annotate_packing,
    contact_quantities,
    particle_quantities,
)

__all__ = [
    "AnalysisError",
    "AnalysisParams",
    "BOTTOM_CLASSES",
    "Bootstrap",
    "CONTACT_CLASSES",
    "Histogram",
    "NOT_BOTTOM",
    "annotate_packing",
    "comparison_table",
    "compute_stats",
    "contact_quantities",
    "merge_files",
    "merge_packings",
    "particle_quantities",
    "predict_fz",
    "protocol_comparison",
    "rho_nc_table",
]
