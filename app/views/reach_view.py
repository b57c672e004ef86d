"""The reachable part of the C-space: a translucent hatch over the heat map where the gripper
(finger size, opening, stroke) or the arm cannot take the grasp.

Cells that are infeasible anyway (already grey on the heat map) are left clear; reachable cells
are clear too, so the colours of S show through exactly where the gripper can act.
"""

from __future__ import annotations

import numpy as np
import viser
from numpy.typing import NDArray

from app.views import _nodes as nd
from app.views.layout import CSPACE_ORIGIN, CSPACE_SIZE, Z_CURVES, Z_HEAT
from graspcore.gripper import CODE_INDEX

Z_REACH = 0.5 * (Z_HEAT + Z_CURVES)
HATCH_RGB = (40, 40, 48)
ARM_RGB = (70, 20, 90)  # cells the gripper could take but the arm cannot reach
ALPHA_SOLID = 90
ALPHA_STRIPE = 175


def reach_rgba(gripper_ok: NDArray[np.bool_], arm_ok: NDArray[np.bool_], code: NDArray[np.int8]) -> NDArray[np.uint8]:
    """RGBA image (n, n, 4) with ``img[j, i]`` for the pair (s1_i, s2_j), row 0 at the bottom.

    Parameters
    ----------
    gripper_ok : (n, n) the gripper can take the pair (axis 0 = s1).
    arm_ok : (n, n) the arm reaches it.
    code : (n, n) the gripper's reason codes (infeasible cells stay clear).
    """
    n = gripper_ok.shape[0]
    g = np.ascontiguousarray(gripper_ok.T)
    a = np.ascontiguousarray(arm_ok.T)
    infeasible = np.ascontiguousarray(code.T) == CODE_INDEX["infeasible"]
    i, j = np.meshgrid(np.arange(n), np.arange(n))
    period = max(6, n // 40)
    stripe = ((i + j) % period) < max(2, period // 3)
    img = np.zeros((n, n, 4), dtype=np.uint8)
    bad_grip = ~g & ~infeasible
    bad_arm = g & ~a
    for mask, rgb in ((bad_grip, HATCH_RGB), (bad_arm, ARM_RGB)):
        img[mask, :3] = rgb
        img[mask, 3] = np.where(stripe[mask], ALPHA_STRIPE, ALPHA_SOLID)
    return img


class ReachOverlay:
    """The ``/cspace/reach`` image node of one client."""

    def __init__(self, scene: viser.SceneApi) -> None:
        self.scene = scene
        self.diff = nd.Diff()
        self._node: viser.ImageHandle | None = None

    def show(self, rgba: NDArray[np.uint8] | None, visible: bool) -> None:
        """Draw (or hide, for None or not ``visible``) the overlay."""
        if not self.diff.changed("reach", (rgba, visible)):
            return
        if rgba is None or not visible:
            if self._node is not None:
                self._node.visible = False
            return
        n = rgba.shape[0]
        c = CSPACE_ORIGIN + CSPACE_SIZE / 2
        off = -0.5 * CSPACE_SIZE / n  # node i sits at s_i = i L / n, like the heat map
        pos = (float(c[0] + off), float(c[1] + off), Z_REACH)
        if self._node is None:
            self._node = self.scene.add_image(
                "/cspace/reach", rgba, CSPACE_SIZE, CSPACE_SIZE, format="png", position=pos,
                cast_shadow=False, receive_shadow=False,
            )  # fmt: skip
        else:
            self._node.image = rgba
            self._node.position = pos
            self._node.visible = True
