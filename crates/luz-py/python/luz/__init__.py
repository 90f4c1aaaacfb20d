"""luz: a physically based path tracer for Mitsuba 3 XML scenes, from Python.

Scenes render to NumPy arrays, BSDFs answer vectorized queries, and luz's bias test compares
renders, so that luz and Mitsuba 3 can be cross-checked side by side in one notebook::

    import luz
    scene = luz.load_file("scenes/cornell-box.xml", spp=64)   # defines as keyword arguments
    img = luz.render(scene, seed=1)                           # H×W×4 float32 (a luz.Image)
    bsdf = luz.load_bsdf('<bsdf type="ward"><string name="variant" value="ward-duer"/></bsdf>')
    f = bsdf.eval(wi, wo)                                     # wi, wo: N×3 → N×3

Conventions (ARCHITECTURE.md): BSDFs work in the local shading frame, z = the normal; ``wi``
points towards the previous path vertex (the camera side, Mitsuba's ``si.wi``), ``wo`` is the
direction a sample produces; both point away from the surface. The one difference from
Mitsuba: **luz's ``eval`` has no cosine** — it returns f(wi, wo), and Mitsuba's
``bsdf.eval(ctx, si, wo)`` equals ``luz eval · |cos θo|``. ``pdf`` is a solid-angle density in
both; a sample's ``weight`` is f·|cos θo|/pdf in both.
"""

from __future__ import annotations

import os
from typing import Mapping, Optional, Union

import numpy as np

from ._luz import (
    BSDF_FLAGS,
    BiasReport,
    Bsdf,
    BsdfSamples,
    Scene,
    SceneError,
    __version__,
    bias_test,
    bsdf_names,
    load_bsdf,
    load_bsdf_file,
    load_file,
    load_string,
    read,
)
from . import _luz

__all__ = [
    "BSDF_FLAGS",
    "BiasReport",
    "Bsdf",
    "BsdfSamples",
    "Image",
    "Scene",
    "SceneError",
    "__version__",
    "bias_test",
    "bsdf_names",
    "load_bsdf",
    "load_bsdf_file",
    "load_file",
    "load_string",
    "read",
    "render",
    "write",
]

_META = ("spp", "spp_requested", "seed", "interrupted", "seconds", "nonfinite")


class Image(np.ndarray):
    """A rendered image: an (H, W, 4) float32 NumPy array (linear RGB and alpha) that also
    carries how it was rendered.

    Attributes: ``spp`` (samples per pixel reached), ``spp_requested`` (None for a render
    bounded by time only), ``seed``, ``interrupted`` (Ctrl-C or a time budget stopped it before
    ``spp_requested``), ``seconds`` (wall time of the render), ``nonfinite`` (NaN/Inf samples
    dropped; expected 0). Views and results of arithmetic keep these attributes;
    ``np.asarray(img)`` is the plain array.
    """

    spp: Optional[int]
    spp_requested: Optional[int]
    seed: Optional[int]
    interrupted: Optional[bool]
    seconds: Optional[float]
    nonfinite: Optional[int]

    def __new__(cls, array, **meta):
        obj = np.asarray(array).view(cls)
        for k in _META:
            setattr(obj, k, meta.get(k))
        return obj

    def __array_finalize__(self, obj):
        for k in _META:
            setattr(self, k, getattr(obj, k, None))

    def __repr__(self):
        return (
            f"luz.Image(shape={self.shape}, dtype={self.dtype}, spp={self.spp}, seed={self.seed},"
            f" interrupted={self.interrupted}, seconds={self.seconds})"
        )


def render(
    scene: Scene,
    spp: Optional[int] = None,
    seed: Optional[int] = None,
    threads: Optional[int] = None,
    time: Optional[float] = None,
) -> Image:
    """Renders ``scene`` and returns the developed film as an (H, W, 4) float32 ``luz.Image``.

    ``spp`` and ``seed`` override the scene's ``<sampler>``; ``threads`` limits the worker
    threads (default: all cores); ``time`` is a wall-clock budget in seconds (with ``spp``,
    whichever ends first; without, the render runs until the budget). The same scene, spp and
    seed give the same image bit for bit as ``luz render`` on the command line, whatever
    ``threads`` says.

    The GIL is released while rendering. Ctrl-C (KeyboardInterrupt) stops the render between
    passes of 4 spp, as the command line does: the image of the passes finished so far is
    returned with ``interrupted`` True and ``spp`` the samples reached (KeyboardInterrupt is
    raised only if not even one pass had finished). Other exceptions raised by signal handlers
    stop the render and propagate.
    """
    data, spp_done, requested, seed_used, interrupted, seconds, nonfinite = _luz._render(
        scene, spp=spp, seed=seed, threads=threads, time=time
    )
    return Image(
        data,
        spp=spp_done,
        spp_requested=requested,
        seed=seed_used,
        interrupted=interrupted,
        seconds=seconds,
        nonfinite=nonfinite,
    )


def write(
    path: Union[str, os.PathLike],
    img,
    attributes: Optional[Mapping[str, str]] = None,
) -> None:
    """Writes an (H, W, 3) or (H, W, 4) image by the extension of ``path``: ``.exr`` as linear
    float32 OpenEXR (RGB or RGBA), ``.png`` as an 8-bit sRGB preview (clipped to [0, 1]).

    Written atomically (a temporary file renamed over ``path``). ``attributes`` go into the EXR
    header as strings; a ``luz.Image`` adds ``luz:spp``, ``luz:seed`` and ``luz:interrupted``,
    as ``luz render`` writes them. Raises ValueError for a bad array (shape, dtype, NaN/Inf)
    and OSError when the file cannot be written.
    """
    attrs = {}
    if isinstance(img, Image):
        for key, value in (
            ("luz:spp", img.spp),
            ("luz:seed", img.seed),
            ("luz:interrupted", img.interrupted),
        ):
            if value is not None:
                attrs[key] = str(value).lower() if isinstance(value, bool) else str(value)
    attrs.update({str(k): str(v) for k, v in (attributes or {}).items()})
    _luz._write(os.fspath(path), np.asarray(img), sorted(attrs.items()))
