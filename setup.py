"""The one compiled part of robocodraw: the sparse planning engine's C kernels, loaded with ctypes
(robocodraw/planning/_sparse_c.py). Everything else is configured in pyproject.toml."""

from setuptools import Extension, setup

setup(
    ext_modules=[
        Extension(
            "robocodraw.planning._sparse_engine",
            sources=["src/robocodraw/planning/_sparse_engine.c"],
            libraries=["m"],
            extra_compile_args=["-O3", "-Wall", "-Wextra", "-Werror=implicit-function-declaration"],
        )
    ]
)
