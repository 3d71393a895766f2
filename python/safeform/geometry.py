"""Planar geometry of safeform's barriers [m]."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from . import _safeform


def signed_distance(polygon: ArrayLike, point: ArrayLike) -> dict[str, Any]:
    """Signed distance from `point` [m] to a simple polygon given as vertices [K, 2] [m].

    Returns a dict: "distance_m" (> 0 outside, < 0 inside), "closest_point_m" (on the boundary)
    and "gradient" (unit, pointing outward). Raises safeform.Error for a polygon that is not
    simple (fewer than 3 vertices, zero area, crossing edges).
    """
    out = _safeform._signed_distance(np.asarray(polygon, dtype=float), np.asarray(point, dtype=float))
    out["closest_point_m"] = np.asarray(out["closest_point_m"]).reshape(2)
    out["gradient"] = np.asarray(out["gradient"]).reshape(2)
    return out
