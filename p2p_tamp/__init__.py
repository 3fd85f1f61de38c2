"""p2p_tamp: Points2Plans long-horizon manipulation planning from segmented point clouds."""

__version__ = "0.1.0"
