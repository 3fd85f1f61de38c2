"""Hand-built scenes with known ground truth, shared by tests and examples.

Default cupboard: shelves 0.6 m wide (x ∈ [−0.3, 0.3]), 0.3 m deep (y ∈ [−0.15, 0.15]);
``shelf_low`` top at z = 0.30, ``shelf_high`` top at z = 0.55 (board 2 cm thick).
"""

from __future__ import annotations

from p2p_tamp.sim.environment import BinSpec, CabinetSpec, CupboardSpec, EnvironmentSpec
from p2p_tamp.sim.scene import CameraSpec, Scene, SceneObject

_LOW = 0.30
_RED, _GREEN, _BLUE = (0.9, 0.2, 0.2, 1.0), (0.2, 0.8, 0.3, 1.0), (0.2, 0.3, 0.9, 1.0)


def shelf_scene() -> Scene:
    """Three objects on ``shelf_low`` and one on the table.

    box_1 at (−0.15, 0.08) and box_2 at (0.25, 0.08): box_1 left of box_2; box_2 within 0.1 m of
    the shelf's right edge (boundary). cup_1 at (−0.15, −0.08) stands in front of box_1, so
    cup_1 blocks box_1. cylinder_1 is on the table in front of the cupboard.
    """
    objects = (
        SceneObject("box_1", "box", (0.06, 0.06, 0.1), (-0.15, 0.08, _LOW + 0.0505), color=_RED),
        SceneObject("box_2", "box", (0.06, 0.06, 0.08), (0.25, 0.08, _LOW + 0.0405), color=_GREEN),
        SceneObject("cup_1", "cup", (0.05, 0.05, 0.08), (-0.15, -0.08, _LOW + 0.0405), color=_BLUE),
        SceneObject("cylinder_1", "cylinder", (0.05, 0.05, 0.1), (0.0, -0.35, 0.0505)),
    )
    env = EnvironmentSpec(cupboard=CupboardSpec(), bin=BinSpec(), table_segment=True)
    camera = CameraSpec(eye=(0.0, -1.3, 0.9), target=(0.0, -0.1, 0.28))
    return Scene(objects, env, camera, name="shelf")


def bowl_scene(on_shelf: bool = True) -> Scene:
    """A bowl with a cup inside, on ``shelf_low`` (or on the table), plus a box on the table."""
    bx, by, bz = (0.0, 0.0, _LOW + 0.0305) if on_shelf else (0.0, -0.4, 0.0305)
    objects = (
        SceneObject("bowl_1", "bowl", (0.15, 0.15, 0.06), (bx, by, bz), color=_BLUE),
        SceneObject("cup_1", "cup", (0.05, 0.05, 0.07), (bx, by, bz - 0.03 + 0.008 + 0.0355)),
        SceneObject("box_1", "box", (0.05, 0.05, 0.05), (0.25, -0.4, 0.0255), color=_GREEN),
    )
    env = EnvironmentSpec(cupboard=CupboardSpec(), table_segment=True)
    camera = CameraSpec(eye=(0.0, -1.3, 0.9), target=(0.0, -0.1, 0.28))
    return Scene(objects, env, camera, name="bowl")


def drawer_scene(opening: float = 0.0) -> Scene:
    """A cabinet (no cupboard) with box_1 inside its drawer and cup_1 on the table."""
    cab = CabinetSpec(centre=(0.0, 0.0), width=0.4, depth=0.35, height=0.2, opening=opening)
    ox, oy, oz = cab.drawer_origin
    floor = oz - cab.drawer_size[2] / 2 + 0.015
    objects = (
        SceneObject("box_1", "box", (0.06, 0.06, 0.06), (ox, oy - opening + 0.05, floor + 0.0305)),
        SceneObject("cup_1", "cup", (0.06, 0.06, 0.08), (0.35, -0.45, 0.0405), color=_RED),
    )
    env = EnvironmentSpec(cupboard=None, cabinet=cab, bin=BinSpec(centre=(-0.6, -0.4)))
    camera = CameraSpec(eye=(0.0, -1.2, 1.0), target=(0.0, -0.3, 0.1))
    return Scene(objects, env, camera, name="drawer")
