"""evlog: evidential occupancy grids from recorded robot logs.

The package is layered: :mod:`evlog.evidence` holds the mathematics of the paper
(no I/O), :mod:`evlog.sensors` turns measurements into sensor grids,
:mod:`evlog.recording` reads MCAP and ROS bags, :mod:`evlog.output` writes results,
and :mod:`evlog.cli` is the command line.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("evlog")
except PackageNotFoundError:  # pragma: no cover - running from a source tree
    __version__ = "0.0.0"

__all__ = ["__version__"]
