"""Planning problems built by hand (the core's ``planner::problem``): :class:`Problem`, with
:class:`manikin.Scene` and :class:`manikin.Settings` from the core."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from manikin import _core
from manikin.task import Figure

Root = tuple[float, float, float]
"""A root pose on the floor: ``(x_m, y_m, heading_rad)``."""


class Problem:
    """What to plan: a figure, a scene, start and goal joint angles (radians, one per DOF) and
    root poses (the goal's defaults to the start's), grouped by the figure's default grouping.

    Raises :class:`manikin.ManikinError` naming what is wrong (a wrong number of angles, a value
    that is not finite, a shape pair the collision library cannot answer)."""

    def __init__(
        self,
        figure: Figure,
        scene: _core.Scene,
        start_q: npt.ArrayLike,
        goal_q: npt.ArrayLike,
        start_root: Root | None = None,
        goal_root: Root | None = None,
        name: str = "problem",
    ) -> None:
        self.figure = figure
        self._inner = _core.Problem(
            figure._inner,
            scene,
            np.ascontiguousarray(start_q, dtype=np.float64),
            np.ascontiguousarray(goal_q, dtype=np.float64),
            start_root,
            goal_root,
            name,
        )

    @property
    def name(self) -> str:
        """The problem's name (written into the outputs)."""
        return str(self._inner.name)

    @property
    def branches(self) -> list[str]:
        """The branches that will be planned, in order."""
        return list(self._inner.branches)


__all__ = ["Problem", "Root"]
