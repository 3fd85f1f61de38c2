"""`p2p evaluate --ray` and `p2p generate --ray` on a local Ray cluster started here (the cluster
extra; skipped with that reason where it is not installed): the same records and shards as the
local workers, a worker killed mid-trial retried with every trial recorded once, and a trial
whose worker keeps dying recorded as an error."""

from __future__ import annotations

import importlib.util
import json
import os
import signal
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from p2p_tamp.cli import main

pytestmark = [
    pytest.mark.slow,
    pytest.mark.sim,
    pytest.mark.skipif(
        importlib.util.find_spec("ray") is None, reason="Ray (the cluster extra) is not installed"
    ),
]

CELLS = ["--suite", "packing", "--limit-methods", "points2plans", "greedy", "--objects", "1",
         "--samples", "64", "--json"]  # fmt: skip


@pytest.fixture(scope="module")
def cluster() -> Iterator[None]:
    """One local cluster of 2 CPUs for the module; `--ray auto` joins it."""
    import ray

    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


def trials(out: Path) -> list[dict[str, object]]:
    return [json.loads(line) for line in (out / "trials.jsonl").read_text().splitlines()]


def outcome(trial: dict[str, object]) -> tuple[object, ...]:
    keys = ("key", "scene", "seed", "status", "success", "failure", "score", "steps")
    return tuple(trial[k] for k in keys)


def trial_workers() -> list[int]:
    """Pids of the Ray workers running a trial now (Ray titles them after the task)."""
    found = []
    for pid in (p for p in os.listdir("/proc") if p.isdigit()):
        try:
            title = Path(f"/proc/{pid}/cmdline").read_bytes()
        except OSError:
            continue
        if title.startswith(b"ray::_ray_trial"):
            found.append(int(pid))
    return found


def killer(times: int, stop: threading.Event, killed: list[int]) -> threading.Thread:
    """Kill a worker running a trial `times` times (waiting for each next one to start)."""

    def run() -> None:
        while len(killed) < times and not stop.is_set():
            # a worker titled after the task has started it: killing it now is mid-trial, and
            # killing at once (not after a pause) cannot miss a trial that ends quickly;
            # a worker just killed may still be listed: kill each one once, count each once
            for pid in [p for p in trial_workers() if p not in killed][:1]:
                try:
                    os.kill(pid, signal.SIGKILL)
                    killed.append(pid)
                except ProcessLookupError:
                    pass
            time.sleep(0.02)

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    return thread


def test_evaluate_on_ray_records_what_local_workers_record(
    cluster: None, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    local, remote = tmp_path / "local", tmp_path / "ray"
    args = [*CELLS, "--trials", "1"]
    assert main(["evaluate", *args, "--workers", "0", "--out", str(local)]) == 0
    assert main(["evaluate", *args, "--ray", "auto", "--out", str(remote)]) == 0
    capsys.readouterr()
    ours = sorted(trials(local), key=lambda t: str(t["key"]))
    theirs = sorted(trials(remote), key=lambda t: str(t["key"]))
    assert [outcome(t) for t in theirs] == [outcome(t) for t in ours]
    assert all(t["node"] for t in theirs) and not any(t["node"] for t in ours)
    assert "- Ray cluster `auto`: trials per node " in (remote / "report.md").read_text()
    # the workers' plan-cache entries come back to the run's folder, as the local workers' do
    cached = [sorted(p.name for p in (o / "plan-cache").iterdir()) for o in (local, remote)]
    assert cached[0] and cached[1] == cached[0]
    # one more trial per cell, on local workers: the Ray run resumes like any other
    more = [*CELLS, "--trials", "2", "--workers", "0", "--out", str(remote)]
    assert main(["evaluate", *more]) == 0
    capsys.readouterr()
    assert len(trials(remote)) == 4


def test_workers_share_a_folder_through_its_mirror(cluster: None, tmp_path: Path) -> None:
    from p2p_tamp import cluster as ray_cluster

    driver, one, two = tmp_path / "driver", tmp_path / "one", tmp_path / "two"
    driver.mkdir()
    (driver / "a.json").write_text("1")
    handle = ray_cluster.mirror(driver)
    ray_cluster.pull(handle, one)
    assert (one / "a.json").read_text() == "1"
    (one / "b.json").write_text("2")
    (one / "c.123.tmp").write_text("a write in progress")
    ray_cluster.push(handle, one)
    ray_cluster.pull(handle, two)
    assert sorted(p.name for p in two.iterdir()) == ["a.json", "b.json"]
    ray_cluster.drain(handle, driver)
    assert (driver / "b.json").read_text() == "2"


def test_a_worker_killed_mid_trial_is_retried_and_every_trial_recorded_once(
    cluster: None, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    stop, killed = threading.Event(), []
    thread = killer(1, stop, killed)
    code = main(["evaluate", *CELLS, "--trials", "1", "--ray", "auto", "--out", str(tmp_path)])
    stop.set()
    thread.join()
    capsys.readouterr()
    assert code == 0 and len(killed) == 1
    recorded = trials(tmp_path)
    assert sorted(str(t["key"]) for t in recorded) == sorted({str(t["key"]) for t in recorded})
    assert len(recorded) == 2 and all(t["status"] != "exception" for t in recorded)


def test_a_trial_whose_worker_keeps_dying_is_recorded_as_an_error(
    cluster: None, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from p2p_tamp.cluster import TRIES

    stop, killed = threading.Event(), []
    thread = killer(TRIES, stop, killed)
    # 4 objects: each try lasts seconds, so every one of them is killed before it ends
    args = ["evaluate", "--suite", "packing", "--limit-methods", "points2plans", "--objects", "4",
            "--trials", "1", "--ray", "auto", "--out", str(tmp_path), "--json"]  # fmt: skip
    main(args)
    stop.set()
    thread.join()
    capsys.readouterr()
    (trial,) = trials(tmp_path)
    assert len(killed) == TRIES
    assert trial["status"] == "exception"
    assert str(trial["error"]).startswith(f"the Ray task failed {TRIES} times: ")


def test_generate_on_ray_writes_the_local_workers_shards(
    cluster: None, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    args = ["generate", "--task", "packing", "--transitions", "8", "--shard-size", "4",
            "--seed", "5", "--json"]  # fmt: skip
    assert main([*args, "--workers", "2", "--out", str(tmp_path / "local")]) == 0
    assert main([*args, "--ray", "auto", "--out", str(tmp_path / "ray")]) == 0
    capsys.readouterr()
    manifests = [json.loads((tmp_path / f / "manifest.json").read_text()) for f in ("local", "ray")]
    assert [s["sha256"] for s in manifests[0]["shards"]] == [
        s["sha256"] for s in manifests[1]["shards"]
    ]
