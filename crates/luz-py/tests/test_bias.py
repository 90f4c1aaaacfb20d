"""luz.bias_test: the Welch block test of luz's Rust comparisons, on renders from Python."""

import numpy as np

import luz

WHITE = "0.885809, 0.698859, 0.666422"


def small_box(root, darker=1.0):
    xml = (root / "scenes/cornell-box.xml").read_text().replace('value="256"', 'value="64"')
    assert WHITE in xml
    if darker != 1.0:
        xml = xml.replace(WHITE, ", ".join(str(float(x) * darker) for x in WHITE.split(", ")))
    return luz.load_string(xml)


def renders(scene, seeds):
    return [luz.render(scene, spp=16, seed=s) for s in seeds]


def test_the_same_scene_passes_and_a_darker_white_fails(root):
    box = small_box(root)
    ours = renders(box, range(0, 8))
    ref = renders(box, range(100, 108))
    r = luz.bias_test(ours, ref, blocks=16)
    assert r.passed, r
    assert r.tests == 4 * 4 * 3 and r.block == 16 and r.alpha == 0.01
    assert r.failures == [] and 0.0 < r.min_p <= 1.0
    dark = renders(small_box(root, darker=0.9), range(200, 208))
    r = luz.bias_test(dark, ref)
    assert not r.passed, r
    bx, by, c, p, a, b = r.failures[0]
    assert p < 0.01 / r.tests and a < b, "the darker renders are the darker side"
    # A 4-D stack works as a sequence of images.
    assert luz.bias_test(np.stack(ours), np.stack(ref)).passed
