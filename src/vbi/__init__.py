"""vbi: road vehicle-bridge interaction with varied vehicle speed.

The Python API that notebooks, tests, the CLI and the workflow all call:

- :func:`load_case` - read and validate a case (defaults filled in);
- :func:`simulate` - run it, returning the result as an ``xarray.Dataset``;
- :func:`simulate_many` - run many, returning their datasets or a table of their peaks;
- :func:`write_result` - write a result atomically to NetCDF.

They are imported on first use, so ``import vbi.roughness`` alone stays light.
"""

__version__ = "0.1.0"

__all__ = ["CaseError", "load_case", "simulate", "simulate_many", "write_result", "__version__"]


def __getattr__(name):
    if name in ("CaseError", "load_case"):
        from vbi import case

        return getattr(case, name)
    if name == "simulate":
        from vbi.simulation import simulate

        return simulate
    if name == "simulate_many":
        from vbi.study import simulate_many

        return simulate_many
    if name == "write_result":
        from vbi.io import write_dataset

        return write_dataset
    raise AttributeError(f"module 'vbi' has no attribute {name!r}")
