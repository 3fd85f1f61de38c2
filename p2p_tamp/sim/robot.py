"""The simulator as a robot (`p2p_tamp.planner.robot.Robot`): observe → an Observation (the
scene camera's depth + labels, and the map of the fixed parts), execute a step → what it did.
Its privileged extra, `truth()`, is what the oracle may read; nothing else of the planner sees
the world.
"""

from __future__ import annotations

from types import TracebackType

import numpy as np

from p2p_tamp.optimise.registry import TrueState
from p2p_tamp.perception.clouds import segment_points
from p2p_tamp.perception.observation import MIN_SEGMENT_POINTS, DepthView, Observation
from p2p_tamp.perception.scene_map import MapBox, SceneMap
from p2p_tamp.planner.records import PlanStep
from p2p_tamp.planner.robot import Executed, LookAt
from p2p_tamp.sim.camera import look_at_camera
from p2p_tamp.sim.environment import DRAWER, environment_parts
from p2p_tamp.sim.scene import CameraSpec, Scene
from p2p_tamp.sim.world import World
from p2p_tamp.symbolic.records import Fact
from p2p_tamp.vocabulary import PENETRATION_TOLERANCE


def scene_map(scene: Scene) -> SceneMap:
    """The map of `scene`'s fixed parts (the drawer where it is now)."""
    return SceneMap(
        tuple(
            MapBox(part.name, part.cls, part.origin, part.size)
            for part in environment_parts(scene.environment)
        )
    )


class SimRobot:
    """A PyBullet world as a robot. `world` stays reachable for pictures and tests."""

    penetration_tolerance = PENETRATION_TOLERANCE

    def __init__(self, scene: Scene, *, validate: bool = True) -> None:
        self.world = World(scene, validate=validate)

    def close(self) -> None:
        self.world.close()

    def __enter__(self) -> SimRobot:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    def camera(self, look: LookAt | None = None) -> CameraSpec:
        """The scene's camera, or one for `look` of the same image size."""
        spec = self.world.scene.camera
        if look is None:
            if spec is None:
                raise ValueError(f"scene {self.world.scene.name}: has no camera")
            return spec
        return look_at_camera(
            look.target,
            look.distance,
            look.azimuth,
            look.elevation,
            width=spec.width if spec else 256,
            height=spec.height if spec else 256,
        )

    def observe(self, look: LookAt | None = None) -> Observation:
        """The raw form: depth, labels and camera of a render, with the map."""
        spec = self.camera(look)
        image = self.world.render(spec)
        view = DepthView(
            image.depth,
            image.seg,
            image.intrinsics,
            image.world_from_camera,
            spec.far * 0.999,
        )
        return Observation(image.names, None, view, self.scene_map(), self.world.scene.name)

    def observe_clouds(self, look: LookAt | None = None) -> Observation:
        """The clouds form of :meth:`observe`: every valid pixel of each exact mask
        back-projected (a segment with fewer than MIN_SEGMENT_POINTS is not seen)."""
        raw = self.observe(look)
        view = raw.view
        assert view is not None
        clouds = segment_points(
            view.depth,
            view.labels,
            view.intrinsics,
            view.world_from_camera,
            len(raw.names),
            max_depth=view.max_depth,
            min_points=MIN_SEGMENT_POINTS,
        )
        return Observation(raw.names, tuple(clouds), None, raw.scene_map, raw.source)

    def scene_map(self) -> SceneMap:
        return scene_map(self.world.scene)

    def execute(self, step: PlanStep) -> Executed:
        done = self.world.apply_action(step)
        return Executed(done.penetration, done.fell, done.stable)

    def positions(self) -> dict[str, np.ndarray]:
        """Movable objects' true positions, and the drawer's offset from its closed pose (it
        slides along −y as it opens)."""
        world = self.world
        out = {o.name: np.asarray(o.position, np.float64) for o in world.scene.objects}
        if world.has_part(DRAWER):
            out[DRAWER] = np.array([0.0, -world.drawer_opening, 0.0])
        return out

    def facts(self) -> frozenset[Fact]:
        return frozenset(self.world.pddl_facts())

    def truth(self) -> TrueState:
        """The privileged input of the oracle: the true scene now and its facts."""
        return TrueState(self.world.scene, self.facts())
