"""gipsy-cosim: staggered co-simulation of DEM particles (LIGGGHTS) and thin structures (dolfinx)."""

__version__ = "0.1.0"
__all__ = ["__version__"]
