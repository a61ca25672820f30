# SPDX-License-Identifier: GPL-3.0-or-later
"""LIGGGHTS' neighbour bins: a domain too large for its particles is refused before the engine starts.

LIGGGHTS sorts atoms into cubic bins of half the neighbour cutoff, 0.5 (2 r_max + skin), over the
whole domain, and ends the process ("Too many neighbor bins") when their number passes 2^31 - 1;
below that, each bin costs memory at every neighbour-list build. :func:`check_bins` counts them
(with the ghost layer) and names the keys to change.
"""

from __future__ import annotations

import math

from gipsy_cosim.errors import ConfigError

__all__ = ["MAX_BINS", "check_bins"]

#: Most neighbour bins (LIGGGHTS' own limit, MAXSMALLINT).
MAX_BINS = 2**31 - 1


def check_bins(spec) -> None:
    """Refuse a ``spec`` (a LiggghtsSpec) whose domain would need more than :data:`MAX_BINS` bins."""
    radius = max([spec.radius_max, *(b.radius for b in spec.beams)])
    cut = 2.0 * radius + spec.skin
    size = 0.5 * cut
    bins = math.prod(math.floor(e / size) + 3 for e in spec.extent)
    if bins > MAX_BINS:
        raise ConfigError(
            f"given a domain of {' x '.join(f'{e:g}' for e in spec.extent)} m for particles of radius up "
            f"to {radius:g} m (skin {spec.skin:g} m): {bins:.3g} neighbour bins of {size:.3g} m, expected "
            f"at most {MAX_BINS} (LIGGGHTS' limit); use a smaller domain, larger particles or a larger "
            "dem.skin",
            "dem.domain",
        )
