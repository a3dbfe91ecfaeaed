"""Style stage: face photo -> cartoon avatar with AvatarGAN (two-stream CycleGAN).

Drawing needs no torch: the generator runs as an ONNX file on ONNX Runtime
(:mod:`robocodraw.style.inference`); training, evaluation and export use PyTorch
(:mod:`robocodraw.style.torch_generator`, ``robocodraw[train]``). The aligned frame it works on is
:func:`robocodraw.face.align_face`'s.
"""


def load_default_model():
    """The shipped AvatarGAN generator G_XY, loaded once per process (see :mod:`robocodraw.style.inference`)."""
    from robocodraw.style.inference import load_default_model as load

    return load()


def load_generator(path, direction: str = "xy"):
    """Load a generator from a model or run folder (see :func:`robocodraw.style.inference.load_generator`)."""
    from robocodraw.style.inference import load_generator as load

    return load(path, direction)


def photo_to_avatar(gray_aligned, model=None, *, post=None):
    """Aligned gray frame -> uint8 gray avatar, by ``model`` or the shipped one, finished as ``post``
    (an :class:`AvatarPostProcessing`) says (see :func:`robocodraw.style.inference.photo_to_avatar`)."""
    from robocodraw.style.inference import photo_to_avatar as run

    return run(gray_aligned, model, post=post)


def __getattr__(name: str):
    """``AvatarPostProcessing`` (:class:`robocodraw.style.inference.AvatarPostProcessing`), imported on first use."""
    if name == "AvatarPostProcessing":
        from robocodraw.style.inference import AvatarPostProcessing

        return AvatarPostProcessing
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "AvatarPostProcessing",
    "load_default_model",
    "load_generator",
    "photo_to_avatar",
]
