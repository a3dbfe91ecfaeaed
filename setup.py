"""The compiled parts of robocodraw, loaded with ctypes: the sparse planning engine's C kernels
(robocodraw/planning/_sparse_c.py) and the thinning loop of the stroke stage
(robocodraw/strokes/thinning.py). Everything else is configured in pyproject.toml."""

from setuptools import Extension, setup

setup(
    ext_modules=[
        Extension(
            "robocodraw.planning._sparse_engine",
            sources=["src/robocodraw/planning/_sparse_engine.c"],
            libraries=["m"],
            extra_compile_args=["-O3", "-Wall", "-Wextra", "-Werror=implicit-function-declaration"],
        ),
        Extension(
            "robocodraw.strokes._thin",
            sources=["src/robocodraw/strokes/_thin.c"],
            extra_compile_args=["-O3", "-Wall", "-Wextra", "-Werror=implicit-function-declaration"],
        ),
    ]
)
