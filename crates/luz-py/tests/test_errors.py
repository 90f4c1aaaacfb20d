"""Bad input raises Python exceptions with luz's messages; the interpreter never crashes."""

import numpy as np
import pytest

import luz

BAD_SCENE = """<scene version="3.0.0">
    <bsdf type="diffuse">
        <float name="reflectanse" value="0.5"/>
    </bsdf>
</scene>
"""


def test_a_malformed_scene_raises_scene_error_with_file_line_col(tmp_path):
    path = tmp_path / "bad.xml"
    path.write_text(BAD_SCENE)
    with pytest.raises(luz.SceneError) as e:
        luz.load_file(path)
    assert isinstance(e.value, ValueError)
    assert str(e.value).startswith(f"{path}:3:9:"), str(e.value)
    assert "reflectanse" in str(e.value)
    assert (e.value.file, e.value.line, e.value.col) == (str(path), 3, 9)
    with pytest.raises(luz.SceneError, match=r"^<string>:3:9:"):
        luz.load_string(BAD_SCENE)
    with pytest.raises(luz.SceneError, match="not xml|expected|unexpected|parse|XML"):
        luz.load_string("<scene version='3.0.0'><bsdf></scene>")
    with pytest.raises(luz.SceneError, match="cannot read scene file") as e:
        luz.load_file(tmp_path / "missing.xml")
    assert e.value.line is None


def test_a_bad_bsdf_raises_with_its_position():
    with pytest.raises(luz.SceneError, match=r"^<bsdf>:1:1: .*unknown bsdf type 'nope'"):
        luz.load_bsdf('<bsdf type="nope"/>')
    with pytest.raises(luz.SceneError, match="alpha"):
        luz.load_bsdf('<bsdf type="ward"><float name="alpha" value="x"/></bsdf>')
    with pytest.raises(ValueError, match="define"):
        luz.load_string("<scene version='3.0.0'/>", bad=[1, 2])


B = luz.load_bsdf('<bsdf type="diffuse"/>')
UP = np.array([[0.0, 0.0, 1.0]] * 4)


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda: B.eval(np.zeros((4, 2)), UP), r"shape \(N, 3\)"),
        (lambda: B.eval(np.zeros((2, 2, 3)), UP), r"shape \(N, 3\)"),
        (lambda: B.eval(UP.astype(np.complex64), UP), "dtype complex64"),
        (lambda: B.eval(UP.astype(bool), UP), "dtype bool"),
        (lambda: B.eval(np.array([["a", "b", "c"]]), UP), "real numbers"),
        (lambda: B.eval(np.array([[np.nan, 0, 1]]), UP[:1]), r"non-finite value \(NaN\) at index \[0, 0\]"),
        (lambda: B.eval(UP, np.array([[0, np.inf, 1.0]])), "non-finite"),
        (lambda: B.eval(UP * 2, UP), "length 2"),
        (lambda: B.eval(UP[:3], UP), "3 rows where the other arguments have 4"),
        (lambda: B.pdf(UP, UP, mode="radiant"), "mode"),
        (lambda: B.sample(UP, [0.5] * 4, [[0.5, 1.5]] * 4), r"\[0, 1\]"),
        (lambda: B.sample(UP, [[0.5]] * 4, [[0.5, 0.5]] * 4), r"u1 must have shape"),
        (lambda: B.sample(UP, [0.5] * 3, [[0.5, 0.5]] * 4), "rows"),
        (lambda: B.albedo(np.zeros((2, 2))), "1-D"),
        (lambda: B.albedo(30.0, samples=1), "at least 2"),
        (lambda: luz.write("x.exr", np.zeros((4, 4))), r"shape \(height, width, 3 or 4\)"),
        (lambda: luz.write("x.exr", np.full((4, 4, 3), np.nan)), "non-finite"),
        (lambda: luz.write("x.tiff", np.zeros((4, 4, 3))), r"\.exr .* \.png"),
        (lambda: luz.bias_test([np.zeros((32, 32, 3))], [np.zeros((32, 32, 3))] * 2), "at least two"),
        (lambda: luz.bias_test([np.zeros((32, 32, 3))] * 2, [np.zeros((16, 16, 3))] * 2), "same size"),
        (lambda: luz.bias_test([np.zeros((8, 8, 3))] * 2, [np.zeros((8, 8, 3))] * 2), "do not fit"),
    ],
)
def test_bad_arrays_raise_value_error(call, message):
    with pytest.raises(ValueError, match=message):
        call()


def test_bad_render_arguments_raise_value_error():
    scene = luz.load_string(
        "<scene version='3.0.0'><sensor type='perspective'>"
        "<film type='hdrfilm'><integer name='width' value='8'/><integer name='height' value='8'/></film>"
        "</sensor></scene>"
    )
    for kw, msg in [
        ({"spp": 0}, "spp must be at least 1"),
        ({"seed": -1}, "seed"),
        ({"threads": 0}, "threads must be at least 1"),
        ({"time": -1.0}, "time must be a positive"),
        ({"time": float("nan")}, "time must be a positive"),
    ]:
        with pytest.raises(ValueError, match=msg):
            luz.render(scene, **kw)
    assert luz.render(scene, spp=1).shape == (8, 8, 4)


def test_an_unwritable_path_raises_os_error(tmp_path):
    with pytest.raises(OSError, match="cannot write"):
        luz.write(tmp_path / "no" / "such" / "dir.exr", np.zeros((4, 4, 3), np.float32))
    with pytest.raises(OSError, match="cannot read"):
        luz.read(tmp_path / "missing.exr")


def test_loader_warnings_are_python_warnings():
    xml = (
        "<scene version='3.0.0'><bsdf type='diffuse'/><sensor type='perspective'><film type='hdrfilm'>"
        "<integer name='width' value='8'/><integer name='height' value='8'/></film></sensor></scene>"
    )
    with pytest.warns(UserWarning, match=r"<string>:1:24: <bsdf> at the top level without an id is never used"):
        scene = luz.load_string(xml)
    assert len(scene.warnings) == 1 and "never used" in scene.warnings[0]
