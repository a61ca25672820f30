# SPDX-License-Identifier: GPL-3.0-or-later
"""Helpers shared by tests in several folders (builders only: no engine work at import).

- :mod:`tests.support.liggghts_specs`: the pieces of a ``gipsy_liggghts.spec.LiggghtsSpec``
  (materials, domains, a packed or a single sphere, a rod of beam spheres, a plate of shell
  triangles, penalty contacts) and two whole specs with defaults and keyword overrides.
- :mod:`tests.support.processes`: running ``gipsy`` in a child process that starts its own MPI job.

Import them as ``from tests.support.liggghts_specs import ...``. The repository root is on
``sys.path`` wherever the tests run: ``python3 -m pytest`` (also under ``mpirun -n 2``) puts the
working directory, the root, there, and the case modules that tests start as
``python -m tests.liggghts.<case>`` are run with the root as working directory.
"""
