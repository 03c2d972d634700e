"""vbi: road vehicle-bridge interaction with varied vehicle speed.

The Python API that notebooks, tests, the CLI and the workflow all call:

- :func:`load_case` - read and validate a case (defaults filled in);
- :func:`simulate` - run it, returning the result as an ``xarray.Dataset``;
- :func:`write_result` - write a result atomically to NetCDF.
"""

__version__ = "0.1.0"

from vbi.case import CaseError, load_case  # noqa: E402
from vbi.io import write_dataset as write_result  # noqa: E402
from vbi.simulation import simulate  # noqa: E402

__all__ = ["CaseError", "load_case", "simulate", "write_result", "__version__"]
