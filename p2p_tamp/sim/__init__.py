"""The simulator: scenes, PyBullet world, camera, primitives and ground-truth predicates.

The only package that imports pybullet. Every PyBullet call takes an explicit client id.
"""
