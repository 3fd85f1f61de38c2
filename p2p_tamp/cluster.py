"""Ray for `p2p evaluate --ray` and `p2p generate --ray` (the optional `cluster` extra).

Each trial (or shard) is one Ray task of one CPU: its own PyBullet client, torch threads set to
the task's CPUs, the planner's checkpoint loaded once per worker process and kept there (the
runner's per-process cache). Nothing assumes a shared file system: what a task reads (the scene
files, the domain, the checkpoints) goes to the workers through Ray's object store as a `Bundle`,
unpacked once per worker process; what it writes comes back as its return value and is written
by the driver, as results arrive, into the same files the local workers write, so that
`--resume` and `--report-only` work unchanged and a run may switch between local workers and
Ray between invocations.

Faults: a task whose worker dies (killed, out of memory) is run again by Ray, up to `TRIES`
times in all; after that the driver records the trial as an exception naming the failure (a
trial is never dropped). A driver that dies leaves the trials recorded so far, and `--resume`
runs the rest. Ctrl-C cancels the running tasks.
"""

from __future__ import annotations

import atexit
import hashlib
import os
import shutil
import tempfile
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Final, TypeVar

from p2p_tamp.files import atomic_write_bytes

T = TypeVar("T")

#: Runs of one task at most: the first, and Ray's retries when its worker dies.
TRIES: Final = 3
MISSING: Final = "--ray needs Ray, the cluster extra: python3 -m pip install -e '.[cluster]'"


def ray_module() -> Any:
    """The ray package; ValueError with the install line when it is not installed."""
    try:
        import ray
    except ImportError:
        raise ValueError(MISSING) from None
    return ray


def connect(address: str) -> bool:
    """Connect this process to a cluster: "local" starts one on this machine (its CPUs), "auto"
    joins the one RAY_ADDRESS names (or that runs here), anything else is the head's address.
    Returns whether this call started Ray (and so should `shutdown` it)."""
    ray = ray_module()
    if ray.is_initialized():
        return False
    options: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False}
    try:
        if address == "local":
            ray.init(num_cpus=os.cpu_count(), **options)
        else:
            ray.init(address=address, **options)
    except (ConnectionError, RuntimeError, ValueError) as error:
        text = " ".join(str(error).split())[:200]
        raise ValueError(f"--ray {address}: cannot connect to a Ray cluster: {text}") from None
    return True


@contextmanager
def session(address: str) -> Iterator[Any]:
    """The ray module, connected to `address` for the block (and shut down after it when the
    block's connection started Ray)."""
    started = connect(address)
    ray = ray_module()
    try:
        yield ray
    finally:
        if started:
            ray.shutdown()


def completed(running: dict[Any, T]) -> Iterator[tuple[T, Any, str]]:
    """(what the task was for, its value, "") as each task of `running` (object ref → the
    caller's key; the caller may add more while iterating) finishes, or (key, None, the error
    in one line) for a task that failed `TRIES` times. Ctrl-C cancels the running tasks."""
    ray = ray_module()
    try:
        while running:
            (ref,), _ = ray.wait(list(running), num_returns=1)
            key = running.pop(ref)
            try:
                value = ray.get(ref)
            except ray.exceptions.RayError as error:  # its worker died TRIES times
                text = " ".join(str(error).split())[:300]
                yield key, None, f"the Ray task failed {TRIES} times: {text}"
                continue
            yield key, value, ""
    except KeyboardInterrupt:
        for ref in running:
            ray.cancel(ref, force=True)
        raise


def cluster_cpus() -> int:
    """The CPUs of the connected cluster, at least 1."""
    return max(1, int(ray_module().cluster_resources().get("CPU", 1)))


def node() -> str:
    """The node this task runs on, "IP/node id" (the id's first 8 digits: several nodes may
    share an address), for per-node counts."""
    ray = ray_module()
    return f"{ray.util.get_node_ip_address()}/{ray.get_runtime_context().get_node_id()[:8]}"


@dataclass(frozen=True)
class Bundle:
    """Files as bytes by relative path; `key` names the content (workers unpack it once)."""

    files: Mapping[str, bytes]
    key: str


def bundle(sources: Mapping[str, Path]) -> Bundle:
    """Relative name → a file or a folder (its files, recursively) on the driver."""
    files: dict[str, bytes] = {}
    for name, source in sources.items():
        if source.is_dir():
            for path in sorted(p for p in source.rglob("*") if p.is_file()):
                files[f"{name}/{path.relative_to(source).as_posix()}"] = path.read_bytes()
        else:
            files[name] = source.read_bytes()
    digest = hashlib.sha256()
    for name in sorted(files):
        digest.update(name.encode() + b"\0" + hashlib.sha256(files[name]).digest())
    return Bundle(files, digest.hexdigest()[:16])


_UNPACKED: dict[str, Path] = {}


def unpack(files: Bundle) -> Path:
    """The folder in this worker process where `files` are (written on first use)."""
    root = _UNPACKED.get(files.key)
    if root is None:
        root = Path(tempfile.mkdtemp(prefix=f"p2p-{files.key}-"))
        atexit.register(shutil.rmtree, root, ignore_errors=True)
        for name, data in files.files.items():
            path = root / name
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_bytes(data)
        _UNPACKED[files.key] = root
    return root


class _Mirror:
    """A Ray actor: a folder's files (name → bytes) in the order they arrived, for workers that
    each keep a copy of the folder (the plan cache, which local workers share on disk)."""

    def __init__(self, files: dict[str, bytes]) -> None:
        self._files = dict(files)
        self._order = list(files)

    def put(self, files: dict[str, bytes]) -> None:
        for name, data in files.items():
            if name not in self._files:
                self._order.append(name)
                self._files[name] = data

    def since(self, start: int) -> tuple[dict[str, bytes], int]:
        """The files that arrived after the first `start`, and how many there are now."""
        return {n: self._files[n] for n in self._order[start:]}, len(self._order)


def _folder_files(folder: Path, skip: set[str] | frozenset[str] = frozenset()) -> dict[str, bytes]:
    """The finished files directly in `folder` (not the `.tmp` files of a write in progress)."""
    if not folder.is_dir():
        return {}
    return {
        p.name: p.read_bytes()
        for p in sorted(folder.iterdir())
        if p.is_file() and p.suffix != ".tmp" and p.name not in skip
    }


def mirror(folder: Path) -> Any:
    """On the driver: an actor holding `folder`'s files (it takes no CPU from the trials)."""
    actor = ray_module().remote(num_cpus=0)(_Mirror)
    return actor.remote(_folder_files(folder))


@dataclass
class _Synced:
    """What this worker process has of a mirror: how many of its files, and their names."""

    count: int = 0
    names: set[str] = field(default_factory=set)


_SYNCED: dict[str, _Synced] = {}


def pull(handle: Any, folder: Path) -> None:
    """On a worker, before a task: write into `folder` the mirror's files it has not seen."""
    synced = _SYNCED.setdefault(str(folder), _Synced())
    files, synced.count = ray_module().get(handle.since.remote(synced.count))
    _write_missing(folder, files)
    synced.names.update(files)


def push(handle: Any, folder: Path) -> None:
    """On a worker, after a task: send the mirror the files this task added to `folder`."""
    synced = _SYNCED.setdefault(str(folder), _Synced())
    new = _folder_files(folder, synced.names)
    if new:
        ray_module().get(handle.put.remote(new))
        synced.names.update(new)


def drain(handle: Any, folder: Path) -> None:
    """On the driver, at the end: write into `folder` what the workers added to the mirror."""
    files, _ = ray_module().get(handle.since.remote(0))
    _write_missing(folder, files)


def _write_missing(folder: Path, files: Mapping[str, bytes]) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    for name, data in files.items():
        if not (folder / name).exists():
            atomic_write_bytes(folder / name, data)
