# SPDX-License-Identifier: GPL-3.0-or-later
"""The LIGGGHTS adapter: spec (validated input), binding (ctypes), helper (C++), engine."""
