"""Everything else is in pyproject.toml; this file only declares the C extension."""

from setuptools import Extension, setup

# The encoder's inference kernels in C (p2p_tamp/model/_kernels.c). Optional: without a C
# compiler the package still installs, and the encoder runs the same steps in torch.
setup(
    ext_modules=[Extension("p2p_tamp.model._kernels", ["p2p_tamp/model/_kernels.c"], optional=True)]
)
