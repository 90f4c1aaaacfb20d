"""Writes the small images the scenes in scenes/lights/ use (run with validation/.venv/bin/python).

envmap.exr   64×32 lat-long environment: a colour per quarter of u (red, green, blue, yellow
             from u = 0), brighter towards v = 0 (the top row), and a bright warm 'sun' of 3×2
             texels centred on texel (40, 9).
texture.png  32×32 sRGB picture: a 4×4 checker of distinct colours with a white texel row at the
             top (row 0) and a black column on the left (column 0), so flips show.
emission.png 16×8 sRGB picture for an area light's radiance: a horizontal ramp, red to blue.
roughness.png 16×8 8-bit grey picture for a roughness (rough-texture.xml): stripes of 2 columns
             alternating between stored values 40 and 170 (sRGB-decoded, as Mitsuba reads an
             8-bit bitmap unless `raw`: 0.021 and 0.402), each row 6 higher than the one above.
"""

from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent


def envmap():
    w, h = 64, 32
    img = np.zeros((h, w, 3), np.float32)
    quarter = [(1.0, 0.25, 0.2), (0.25, 1.0, 0.25), (0.2, 0.3, 1.0), (1.0, 0.9, 0.2)]
    for y in range(h):
        for x in range(w):
            c = np.array(quarter[x * 4 // w], np.float32)
            img[y, x] = c * (0.2 + 0.8 * (1.0 - (y + 0.5) / h))
    img[8:10, 39:42] = (60.0, 45.0, 30.0)
    return img


def texture():
    n = 32
    palette = [(0.9, 0.2, 0.1), (0.1, 0.7, 0.2), (0.15, 0.2, 0.85), (0.9, 0.8, 0.1)]
    img = np.zeros((n, n, 3), np.float32)
    for y in range(n):
        for x in range(n):
            img[y, x] = palette[((x // 8) + 2 * (y // 8)) % 4]
    img[0, :] = 1.0
    img[:, 0] = 0.0
    return img


def emission():
    w, h = 16, 8
    img = np.zeros((h, w, 3), np.float32)
    for x in range(w):
        t = (x + 0.5) / w
        img[:, x] = (1.0 - t, 0.3, t)
    return img


def roughness():
    w, h = 16, 8
    img = np.zeros((h, w, 1), np.uint8)
    for y in range(h):
        for x in range(w):
            img[y, x, 0] = (40 if (x // 2) % 2 == 0 else 170) + 6 * y
    return img


def to_srgb8(img):
    a = np.clip(img, 0.0, 1.0)
    # Values given as sRGB-encoded already: quantize only.
    return (a * 255.0 + 0.5).astype(np.uint8)


def main():
    import mitsuba as mi
    mi.set_variant("scalar_rgb")
    mi.Bitmap(envmap()).write(str(HERE / "envmap.exr"))
    for name, img in [("texture.png", texture()), ("emission.png", emission())]:
        mi.Bitmap(to_srgb8(img), pixel_format=mi.Bitmap.PixelFormat.RGB).write(str(HERE / name))
    mi.Bitmap(roughness(), pixel_format=mi.Bitmap.PixelFormat.Y).write(str(HERE / "roughness.png"))


if __name__ == "__main__":
    main()
