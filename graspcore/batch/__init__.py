"""Design review at scale: a part catalogue against gripper designs, on Dask.

:func:`run_batch` analyses every part against every gripper design (:class:`DesignSpec`,
read by :func:`load_spec`) on a Dask cluster and writes one Parquet row per part × design;
:func:`write_report` draws the summary. Dask, pyarrow and matplotlib are imported only when
used.
"""

from graspcore.batch.discover import PartRef, discover, expand, iter_parts
from graspcore.batch.rows import COLUMN_NAMES, fc_fraction, part_rows, read_part
from graspcore.batch.run import BatchSummary, Settings, run_batch
from graspcore.batch.spec import DesignSpec, SpecError, load_spec, load_specs, spec_from_dict
from graspcore.batch.store import read_results

__all__ = [
    "COLUMN_NAMES",
    "BatchSummary",
    "DesignSpec",
    "PartRef",
    "Settings",
    "SpecError",
    "discover",
    "expand",
    "fc_fraction",
    "iter_parts",
    "load_spec",
    "load_specs",
    "part_rows",
    "read_part",
    "read_results",
    "run_batch",
    "spec_from_dict",
]
