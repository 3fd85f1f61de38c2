"""`p2p observe`: the simulator's observation of a problem's scene as files a user could have
written themselves (`observation.npz` and `map.json`), for `p2p plan --observation`."""

from __future__ import annotations

import argparse

from p2p_tamp.cli.common import EXIT_OK, emit


def add(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    ob = sub.add_parser("observe")
    ob.add_argument("problem", help="a problem .pddl with its .scene.json beside it (or the scene)")
    ob.add_argument("--out", required=True, help="folder for observation.npz and map.json")
    ob.add_argument(
        "--raw",
        action="store_true",
        help="write depth + labels + camera instead of per-object clouds",
    )
    ob.add_argument("--json", action="store_true", help="one JSON object on stdout")
    ob.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from p2p_tamp.data.problems import load_problem_scene
    from p2p_tamp.perception.observation import save_observation
    from p2p_tamp.sim.robot import SimRobot

    with SimRobot(load_problem_scene(args.problem)) as robot:
        observation = robot.observe() if args.raw else robot.observe_clouds()
    path = save_observation(observation, args.out)
    payload: dict[str, object] = {
        "status": "ok",
        "form": observation.form,
        "observation": str(path),
        "map": str(path.parent / "map.json"),
        "names": list(observation.names),
        "boxes": list(observation.scene_map.names),
    }
    lines = [f"wrote {path} ({observation.form}) and map.json"]
    if observation.clouds is not None:
        counts = [len(c) for c in observation.clouds]
        payload["counts"] = counts
        lines += [
            f"  {n}: {c} points" if c else f"  {n}: not seen"
            for n, c in zip(observation.names, counts, strict=True)
        ]
    lines.append("map: " + ", ".join(observation.scene_map.names))
    emit(args, payload, "\n".join(lines))
    return EXIT_OK
