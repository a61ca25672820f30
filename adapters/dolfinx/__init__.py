# SPDX-License-Identifier: GPL-3.0-or-later
"""The dolfinx structural models (beam, shell) and their shared solvers."""
