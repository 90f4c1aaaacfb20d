"""Writes normalmap.png, the tangent-space normal map of normalmap.xml (run with
validation/.venv/bin/python).

64×64 8-bit RGB, each texel c = (n + 1)/2 of a unit normal n given in the shading frame: x along
increasing u (the file's columns, left to right), y along increasing v (its rows, top to bottom),
z the surface normal.
- rows 0–31: a 2×4 grid of round bumps (spherical caps of radius 7 texels, height field
  h = 0.6·√(r² − d²) in texel units) on a flat background;
- rows 32–63: ripples along u only, h = 1.5·sin(2π·x/16), so their normals tilt in x alone and a
  swapped tangent convention shows.
"""

from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent


def normals():
    n = 64
    h = np.zeros((n, n), np.float64)
    ys, xs = np.mgrid[0:n, 0:n] + 0.5
    for cy in (8.0, 24.0):
        for cx in (8.0, 24.0, 40.0, 56.0):
            d2 = (xs - cx) ** 2 + (ys - cy) ** 2
            cap = 0.6 * np.sqrt(np.maximum(49.0 - d2, 0.0))
            h = np.where(ys < 32, np.maximum(h, cap), h)
    h = np.where(ys >= 32, 1.5 * np.sin(2.0 * np.pi * xs / 16.0), h)
    # Central differences in texel units, clamped at the border.
    dhdx = np.gradient(h, axis=1)
    dhdy = np.gradient(h, axis=0)
    nrm = np.stack([-dhdx, -dhdy, np.ones_like(h)], axis=-1)
    nrm /= np.linalg.norm(nrm, axis=-1, keepdims=True)
    return nrm


def main():
    import mitsuba as mi

    mi.set_variant("scalar_rgb")
    c = (normals() + 1.0) * 0.5
    img = (np.clip(c, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)
    mi.Bitmap(img, pixel_format=mi.Bitmap.PixelFormat.RGB).write(str(HERE / "normalmap.png"))


if __name__ == "__main__":
    main()
