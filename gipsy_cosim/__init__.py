"""gipsy-cosim: staggered co-simulation of DEM particles (LIGGGHTS) and thin structures (dolfinx).

The public Python API (docs/python_api.md): :func:`load`, :func:`validate`, :func:`simulate`, and
the :class:`Simulation` they give; the errors a scene can raise.
"""

from gipsy_cosim import mpi_defaults as _mpi_defaults

_mpi_defaults.apply()  # before MPI and OpenMP start (yield when idle; see gipsy_cosim/mpi_defaults.py)

from gipsy_cosim._version import __version__  # noqa: E402
from gipsy_cosim.api import SceneFile, load, simulate, validate  # noqa: E402, I001
from gipsy_cosim.errors import ConfigError, DivergenceError, EngineError, GipsyError  # noqa: E402, I001
from gipsy_cosim.protocol import StructureNodes  # noqa: E402, I001
from gipsy_cosim.run import RunInterrupted, Simulation  # noqa: E402, I001

__all__ = [
    "__version__",
    "load",
    "validate",
    "simulate",
    "SceneFile",
    "Simulation",
    "StructureNodes",
    "RunInterrupted",
    "GipsyError",
    "ConfigError",
    "EngineError",
    "DivergenceError",
]
