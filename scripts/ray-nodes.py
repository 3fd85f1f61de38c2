"""A simulated multi-node Ray cluster on this machine (`ray.cluster_utils.Cluster`: a head with
no CPUs and N worker nodes of one CPU each, every one its own raylet), running the p2p command
given after `--` with `--ray HEAD` added; the cluster is stopped after it.

    python3 scripts/ray-nodes.py --nodes 4 -- p2p evaluate --suite packing ... --out runs/x
"""

from __future__ import annotations

import argparse
import subprocess
import sys

from ray.cluster_utils import Cluster


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--nodes", type=int, default=4)
    parser.add_argument("command", nargs=argparse.REMAINDER)
    args = parser.parse_args()
    command = args.command[1:] if args.command[:1] == ["--"] else args.command
    cluster = Cluster(initialize_head=True, head_node_args={"num_cpus": 0})
    try:
        for _ in range(args.nodes):
            cluster.add_node(num_cpus=1)
        cluster.wait_for_nodes()
        return subprocess.call([*command, "--ray", cluster.address])
    finally:
        cluster.shutdown()


if __name__ == "__main__":
    sys.exit(main())
