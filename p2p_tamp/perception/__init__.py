"""Depth + segmentation → per-object partial-view point clouds (numpy only, no simulator)."""
