"""Scenes from Python: the same image as the CLI, bit for bit; writing and reading images;
time budgets; Ctrl-C."""

import os
import signal
import threading
import time

import numpy as np
import pytest

import luz
from conftest import run

CORNELL = "scenes/cornell-box.xml"


def test_cornell_box_renders_bit_identical_to_the_cli(root, luz_bin, tmp_path):
    exr = tmp_path / "cli.exr"
    run([luz_bin, "render", root / CORNELL, "--spp", "8", "--seed", "7", "-q", "-o", exr])
    scene = luz.load_file(root / CORNELL)
    img = luz.render(scene, spp=8, seed=7)
    assert isinstance(img, luz.Image) and isinstance(img, np.ndarray)
    assert img.shape == (scene.height, scene.width, 4) == (256, 256, 4)
    assert img.dtype == np.float32
    assert (img.spp, img.seed, img.interrupted, img.nonfinite) == (8, 7, False, 0)
    cli = luz.read(exr)
    assert cli.shape == (256, 256, 4)
    # Same bits in every RGB value (the CLI's EXR is RGB: the film's pixel_format).
    assert np.array_equal(img[..., :3].view(np.uint32), cli[..., :3].view(np.uint32))
    assert 0.2 < float(img[..., 0].mean()) < 0.28


def test_the_thread_count_does_not_change_the_image(root):
    scene = luz.load_file(root / CORNELL)
    a = luz.render(scene, spp=4, seed=3, threads=1)
    b = luz.render(scene, spp=4, seed=3)
    assert np.array_equal(a.view(np.uint32), b.view(np.uint32))
    c = luz.render(scene, spp=4, seed=4)
    assert not np.array_equal(a, c), "another seed gives another image"


def test_defines_are_keyword_arguments(root):
    scene = luz.load_file(root / CORNELL, spp=12)
    assert scene.spp == 12
    assert luz.render(scene, seed=0).spp == 12
    with pytest.raises(luz.SceneError, match="nope"):
        luz.load_file(root / CORNELL, nope=3)


def test_write_and_read_exr_and_png(root, tmp_path):
    scene = luz.load_string(
        (root / CORNELL).read_text().replace('value="256"', 'value="32"')
    )
    img = luz.render(scene, spp=4, seed=1)
    luz.write(tmp_path / "a.exr", img)
    back = luz.read(tmp_path / "a.exr")
    assert np.array_equal(back.view(np.uint32), np.asarray(img).view(np.uint32))
    luz.write(tmp_path / "rgb.exr", img[..., :3], attributes={"note": "x"})
    rgb = luz.read(tmp_path / "rgb.exr")
    assert np.array_equal(rgb[..., :3], img[..., :3]) and np.all(rgb[..., 3] == 1.0)
    luz.write(tmp_path / "a.png", img)
    png = (tmp_path / "a.png").read_bytes()
    assert png.startswith(b"\x89PNG\r\n\x1a\n")
    # Float64 input is accepted and written as float32.
    luz.write(tmp_path / "d.exr", np.asarray(img, dtype=np.float64))
    assert np.array_equal(luz.read(tmp_path / "d.exr"), back)


def test_a_time_budget_renders_whole_passes(root):
    scene = luz.load_string(
        (root / CORNELL).read_text().replace('value="256"', 'value="64"')
    )
    img = luz.render(scene, time=0.5, seed=2)
    assert img.spp_requested is None
    assert img.spp >= 4 and img.spp % 4 == 0
    assert img.interrupted is False, "a budget that ends is not an interruption"


def test_keyboard_interrupt_stops_between_passes_and_returns_the_image(root):
    scene = luz.load_file(root / CORNELL)
    timer = threading.Timer(2.0, os.kill, (os.getpid(), signal.SIGINT))
    start = time.monotonic()
    timer.start()
    try:
        img = luz.render(scene, spp=100_000, seed=5)
    finally:
        timer.cancel()
    elapsed = time.monotonic() - start
    assert img.interrupted is True
    assert 0 < img.spp < 100_000 and img.spp % 4 == 0, img.spp
    assert img.spp_requested == 100_000
    assert elapsed < 60, elapsed
    assert 0.2 < float(img[..., 0].mean()) < 0.28, "the passes rendered, not an empty film"
    # The interpreter goes on: another render works.
    assert luz.render(scene, spp=4, seed=5).spp == 4


def test_other_python_threads_run_while_rendering(root):
    """The GIL is released: a Python thread keeps ticking during the render (with the GIL held
    it could not run a single bytecode until the render returned)."""
    scene = luz.load_file(root / CORNELL)
    ticks = []
    stop = threading.Event()

    def tick():
        while not stop.is_set():
            ticks.append(time.monotonic())
            time.sleep(0.002)

    th = threading.Thread(target=tick)
    th.start()
    try:
        t0 = time.monotonic()
        luz.render(scene, spp=4, seed=9)
        t1 = time.monotonic()
    finally:
        stop.set()
        th.join()
    during = [t for t in ticks if t0 < t < t1]
    assert len(during) >= 10, (len(during), t1 - t0)
