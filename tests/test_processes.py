"""Pool workers die with the command that started them, even when it is killed outright."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest

# A parent with two spawned workers set up by die_with_parent; it prints their pids, then waits.
_PARENT = """
import multiprocessing, os, sys, time
from concurrent.futures import ProcessPoolExecutor
from p2p_tamp.processes import die_with_parent
if __name__ == "__main__":
    pool = ProcessPoolExecutor(2, multiprocessing.get_context("spawn"), die_with_parent)
    pids = set()
    while len(pids) < 2:  # enough tasks that both workers take some
        pids |= {f.result() for f in [pool.submit(time.sleep, 0.2) and pool.submit(os.getpid)
                                     for _ in range(4)]}
    print(" ".join(map(str, sorted(pids))), flush=True)
    time.sleep(600)
"""


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    with open(f"/proc/{pid}/stat") as stat:  # a zombie waiting for init counts as gone
        return stat.read().split()[2] != "Z"


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="prctl is Linux only")
def test_workers_of_a_killed_parent_exit() -> None:
    parent = subprocess.Popen([sys.executable, "-c", _PARENT], stdout=subprocess.PIPE, text=True)
    assert parent.stdout is not None
    workers = [int(p) for p in parent.stdout.readline().split()]
    assert len(workers) == 2 and all(_alive(p) for p in workers)
    parent.send_signal(signal.SIGKILL)  # no shutdown, no finally: what a hard stop does
    parent.wait()
    deadline = time.monotonic() + 20
    while any(_alive(p) for p in workers) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not any(_alive(p) for p in workers)


def test_die_with_parent_reports_support() -> None:
    # In a process of its own: the test run itself should not die with its parent.
    script = "from p2p_tamp.processes import die_with_parent; print(die_with_parent())"
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert out.stdout.strip() == str(sys.platform.startswith("linux"))
