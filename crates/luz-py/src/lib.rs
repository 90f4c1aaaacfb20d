//! `luz._luz`, the native module of the Python package `luz` (see `python/luz/__init__.py`).
//!
//! Everything here is glue: scenes load with `luz_scene`, render with `LoadedScene::render`
//! (the CLI's path), BSDFs are queried through `luz_core::bsdf::Bsdf` and checked with
//! `luz_validate::bsdf`, images are read and written by `luz_render::image_io` and compared by
//! `luz_validate::bias_test`. Arrays are checked before any of that runs: wrong shapes, dtypes,
//! NaN/Inf and non-unit directions raise `ValueError` with the offending index.

use glam::{Vec2, Vec3};
use luz_core::bsdf::{BsdfContext, BsdfFlags, ShadingPoint, TransportMode};
use luz_render::image_io::Image;
use numpy::ndarray::{Array1, Array2, Array3, ArrayD, Dimension};
use numpy::{IntoPyArray, PyArrayDyn, PyArrayMethods};
use pyo3::exceptions::{PyKeyboardInterrupt, PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

pyo3::create_exception!(
    luz,
    SceneError,
    PyValueError,
    "A scene or BSDF that luz cannot load. The message starts with file:line:col where there is \
     one; the attributes `file`, `line` and `col` hold them (None otherwise)."
);

fn scene_error(py: Python<'_>, e: luz_core::props::Error) -> PyErr {
    let err = SceneError::new_err(e.to_string());
    let v = err.value(py);
    let (file, line, col) = match &e.pos {
        Some(p) => (
            Some(p.file.to_string()),
            Some(p.line as u64),
            Some(p.col as u64),
        ),
        None => (None, None, None),
    };
    // Setting attributes on a fresh exception object cannot fail in practice; if it did, the
    // message still carries the position.
    let _ = v.setattr("file", file);
    let _ = v.setattr("line", line);
    let _ = v.setattr("col", col);
    err
}

/// The loader's warnings (e.g. a reflectance above 1) as Python `UserWarning`s, as the CLI
/// prints them; they stay in `Scene.warnings` too.
fn warn_all(py: Python<'_>, warnings: &[String]) -> PyResult<()> {
    let category = py.get_type::<pyo3::exceptions::PyUserWarning>();
    for w in warnings {
        let msg = std::ffi::CString::new(w.replace('\0', " ")).unwrap_or_default();
        PyErr::warn(py, &category, &msg, 2)?;
    }
    Ok(())
}

fn value_error(msg: impl Into<String>) -> PyErr {
    PyValueError::new_err(msg.into())
}

/// `**defines` as the loader's (name, value) pairs: strings as they are, booleans as
/// `true`/`false`, numbers as Python prints them.
fn defines(d: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<(String, String)>> {
    let mut out = Vec::new();
    let Some(d) = d else {
        return Ok(out);
    };
    for (k, v) in d.iter() {
        let k: String = k.extract()?;
        let value = if let Ok(b) = v.cast::<pyo3::types::PyBool>() {
            if b.is_true() { "true" } else { "false" }.to_string()
        } else if let Ok(s) = v.extract::<String>() {
            s
        } else if v.is_instance_of::<pyo3::types::PyInt>()
            || v.is_instance_of::<pyo3::types::PyFloat>()
        {
            v.str()?.to_string()
        } else {
            return Err(value_error(format!(
                "define '{k}' must be a string, number or bool, got {}",
                v.get_type().name()?
            )));
        };
        out.push((k, value));
    }
    Ok(out)
}

// ---------------------------------------------------------------------------------------------
// Arrays in.

/// `obj` as an f32 array: any array-like of real numbers (floats, integers); anything else —
/// complex, bool, object, strings — is a `ValueError`, as is a NaN or infinite element (named by
/// its index) when `finite` is set.
fn floats(obj: &Bound<'_, PyAny>, name: &str, finite: bool) -> PyResult<ArrayD<f32>> {
    let py = obj.py();
    let np = py.import("numpy")?;
    let arr = np.call_method1("asarray", (obj,)).map_err(|e| {
        value_error(format!(
            "{name} must be an array of real numbers: {}",
            e.value(py)
        ))
    })?;
    let dtype = arr.getattr("dtype")?;
    let kind: String = dtype.getattr("kind")?.extract()?;
    if !matches!(kind.as_str(), "f" | "i" | "u") {
        return Err(value_error(format!(
            "{name} must be an array of real numbers (float or integer dtype), got dtype {}",
            dtype.str()?
        )));
    }
    let arr32 = arr.call_method1("astype", ("float32",))?;
    let a = arr32
        .cast::<PyArrayDyn<f32>>()?
        .readonly()
        .as_array()
        .to_owned();
    if finite && let Some((i, v)) = a.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        let idx = numpy::ndarray::indices(a.shape())
            .into_iter()
            .nth(i)
            .map(|d| format!("{:?}", d.slice()))
            .unwrap_or_default();
        return Err(value_error(format!(
            "{name} holds a non-finite value ({v}) at index {idx}"
        )));
    }
    Ok(a)
}

/// Rows of `width` values: an array of shape (N, width) or a single row (width,) (then `one`).
struct Rows {
    data: Vec<f32>,
    width: usize,
    n: usize,
    one: bool,
}

impl Rows {
    fn get(&self, i: usize) -> &[f32] {
        let i = if self.one { 0 } else { i };
        &self.data[i * self.width..(i + 1) * self.width]
    }
}

fn rows(obj: &Bound<'_, PyAny>, name: &str, width: usize) -> PyResult<Rows> {
    let a = floats(obj, name, true)?;
    let shape = a.shape().to_vec();
    let (n, one) = match shape.as_slice() {
        [w] if *w == width => (1, true),
        [n, w] if *w == width => (*n, false),
        _ => {
            return Err(value_error(format!(
                "{name} must have shape (N, {width}) or ({width},), got {shape:?}"
            )));
        }
    };
    Ok(Rows {
        data: a.iter().copied().collect(),
        width,
        n,
        one,
    })
}

/// Unit directions, N×3 or one 3-vector.
fn directions(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Rows> {
    let r = rows(obj, name, 3)?;
    for i in 0..r.n {
        let v = r.get(i);
        let len = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        if (len - 1.0).abs() > 1e-3 {
            return Err(value_error(format!(
                "{name}[{i}] = {v:?} has length {len}; directions must be unit vectors \
                 (within 1e-3) in the local shading frame (z = normal)"
            )));
        }
    }
    Ok(r)
}

/// Values of random numbers in [0, 1].
fn unit_interval(r: &Rows, name: &str) -> PyResult<()> {
    for i in 0..r.n {
        if let Some(v) = r.get(i).iter().find(|v| !(0.0..=1.0).contains(*v)) {
            return Err(value_error(format!(
                "{name}[{i}] = {v}: random numbers must lie in [0, 1]"
            )));
        }
    }
    Ok(())
}

/// The common length of broadcast arguments: each has N rows or a single one.
fn common_len(args: &[(&Rows, &str)]) -> PyResult<usize> {
    let n = args
        .iter()
        .filter(|(r, _)| !r.one)
        .map(|(r, _)| r.n)
        .max()
        .unwrap_or(1);
    for (r, name) in args {
        if !r.one && r.n != n {
            let sizes: Vec<String> = args
                .iter()
                .map(|(r, nm)| {
                    if r.one {
                        format!("{nm}: one row")
                    } else {
                        format!("{nm}: {} rows", r.n)
                    }
                })
                .collect();
            return Err(value_error(format!(
                "{name} has {} rows where the other arguments have {n} ({})",
                r.n,
                sizes.join(", ")
            )));
        }
    }
    Ok(n)
}

fn context(mode: &str) -> PyResult<BsdfContext> {
    let mode = match mode {
        "radiance" => TransportMode::Radiance,
        "importance" => TransportMode::Importance,
        _ => {
            return Err(value_error(format!(
                "mode must be 'radiance' or 'importance', got '{mode}'"
            )));
        }
    };
    Ok(BsdfContext { mode })
}

fn uvs(uv: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Rows>> {
    uv.map(|u| rows(u, "uv", 2)).transpose()
}

fn shading_point(uv: &Option<Rows>, i: usize) -> ShadingPoint {
    match uv {
        Some(r) => {
            let v = r.get(i);
            ShadingPoint {
                uv: Vec2::new(v[0], v[1]),
            }
        }
        None => ShadingPoint::default(),
    }
}

fn vec3(v: &[f32]) -> Vec3 {
    Vec3::new(v[0], v[1], v[2])
}

/// An image array (H, W, C) with C = 3 or 4, as luz's f32 image.
fn image(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Image> {
    let a = floats(obj, name, true)?;
    let shape = a.shape().to_vec();
    let [h, w, c] = shape.as_slice() else {
        return Err(value_error(format!(
            "{name} must have shape (height, width, 3 or 4), got {shape:?}"
        )));
    };
    if !(*c == 3 || *c == 4) || *h == 0 || *w == 0 {
        return Err(value_error(format!(
            "{name} must have shape (height, width, 3 or 4), got {shape:?}"
        )));
    }
    Ok(Image {
        width: *w as u32,
        height: *h as u32,
        channels: *c,
        data: a.iter().copied().collect(),
    })
}

fn image_array<'py>(py: Python<'py>, img: Image) -> PyResult<Bound<'py, PyAny>> {
    let shape = (img.height as usize, img.width as usize, img.channels);
    let a = Array3::from_shape_vec(shape, img.data)
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    Ok(a.into_pyarray(py).into_any())
}

// ---------------------------------------------------------------------------------------------
// Scenes.

/// A loaded Mitsuba 3 scene (from `load_file` or `load_string`), ready to render.
#[pyclass(module = "luz", frozen)]
struct Scene {
    loaded: luz_scene::LoadedScene,
    name: String,
}

#[pymethods]
impl Scene {
    /// Width of the rendered image in pixels (the film's crop window).
    #[getter(width)]
    fn image_width(&self) -> u32 {
        self.loaded.sensor.film.crop_width
    }
    /// Height of the rendered image in pixels (the film's crop window).
    #[getter(height)]
    fn image_height(&self) -> u32 {
        self.loaded.sensor.film.crop_height
    }
    /// The `<sampler>`'s `sample_count`: what `render` uses when `spp` is not given.
    #[getter]
    fn spp(&self) -> u32 {
        self.loaded.sensor.sampler.sample_count
    }
    /// The `<sampler>`'s `seed`: what `render` uses when `seed` is not given.
    #[getter]
    fn seed(&self) -> u64 {
        self.loaded.sensor.sampler.seed
    }
    /// Non-fatal findings of the loader (e.g. a reflectance above 1), with their positions.
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.loaded.warnings.clone()
    }
    /// The file the scene came from (or "<string>").
    #[getter]
    fn name(&self) -> String {
        self.name.clone()
    }
    fn __repr__(&self) -> String {
        format!(
            "<luz.Scene {} {}x{} at {} spp>",
            self.name,
            self.image_width(),
            self.image_height(),
            self.spp()
        )
    }
}

/// Loads a Mitsuba 3 XML scene file. Keyword arguments override the scene's `<default>`s, as
/// `-D name=value` does on the command line (numbers and booleans are written as Mitsuba reads
/// them); an override the scene does not use is an error. Raises `SceneError` (a `ValueError`)
/// with file:line:col.
#[pyfunction]
#[pyo3(signature = (path, **defines))]
fn load_file(
    py: Python<'_>,
    path: PathBuf,
    defines: Option<&Bound<'_, PyDict>>,
) -> PyResult<Scene> {
    let d = self::defines(defines)?;
    let loaded = py
        .detach(|| luz_scene::load_file(&path, &d))
        .map_err(|e| scene_error(py, e))?;
    warn_all(py, &loaded.warnings)?;
    Ok(Scene {
        loaded,
        name: path.display().to_string(),
    })
}

/// Loads a scene given as XML text; file names in it resolve against the current directory.
/// Positions in errors name the file "<string>".
#[pyfunction]
#[pyo3(signature = (xml, **defines))]
fn load_string(py: Python<'_>, xml: &str, defines: Option<&Bound<'_, PyDict>>) -> PyResult<Scene> {
    let d = self::defines(defines)?;
    let xml = xml.to_string();
    let loaded = py
        .detach(|| luz_scene::load_str(&xml, "<string>", std::path::Path::new("."), &d))
        .map_err(|e| scene_error(py, e))?;
    warn_all(py, &loaded.warnings)?;
    Ok(Scene {
        loaded,
        name: "<string>".into(),
    })
}

/// What `_render` hands to `luz.render`, which wraps it as a `luz.Image`.
type RenderResult<'py> = (Bound<'py, PyAny>, u32, Option<u32>, u64, bool, f64, u64);

/// Renders `scene`; returns (image, spp reached, spp requested or None when unbounded, seed,
/// interrupted, seconds, NaN/Inf samples). See `luz.render`.
#[pyfunction]
#[pyo3(signature = (scene, spp=None, seed=None, threads=None, time=None))]
fn _render<'py>(
    py: Python<'py>,
    scene: &Bound<'py, Scene>,
    spp: Option<i64>,
    seed: Option<i64>,
    threads: Option<i64>,
    time: Option<f64>,
) -> PyResult<RenderResult<'py>> {
    let spp = spp
        .map(|s| {
            u32::try_from(s)
                .ok()
                .filter(|s| (1..u32::MAX).contains(s))
                .ok_or_else(|| {
                    value_error(format!("spp must be at least 1 (and below 2³²−1), got {s}"))
                })
        })
        .transpose()?;
    let seed = seed
        .map(|s| u64::try_from(s).map_err(|_| value_error(format!("seed must be ≥ 0, got {s}"))))
        .transpose()?;
    let threads = threads
        .map(|n| {
            usize::try_from(n)
                .ok()
                .filter(|&n| n >= 1)
                .ok_or_else(|| value_error(format!("threads must be at least 1, got {n}")))
        })
        .transpose()?;
    let time = time
        .map(|t| {
            if t > 0.0 && t.is_finite() {
                Ok(Duration::from_secs_f64(t))
            } else {
                Err(value_error(format!(
                    "time must be a positive number of seconds, got {t}"
                )))
            }
        })
        .transpose()?;
    let s = scene.get();
    let mut settings = s
        .loaded
        .render_settings(spp, seed, time)
        .map_err(value_error)?;
    let cancel = AtomicBool::new(false);
    settings.cancel = Some(&cancel);
    let pool = threads
        .map(|n| rayon::ThreadPoolBuilder::new().num_threads(n).build())
        .transpose()
        .map_err(|e| PyRuntimeError::new_err(format!("cannot start {threads:?} threads: {e}")))?;
    let settings = &settings;
    // The render runs on a worker thread without the GIL; this thread waits for it and, every
    // 50 ms, takes the GIL to run Python's signal handlers (Ctrl-C raises KeyboardInterrupt
    // there). A raised exception cancels the render: the pass in flight is dropped, the passes
    // already finished are kept, as `luz render` does on Ctrl-C.
    let (result, signal) = py.detach(|| {
        std::thread::scope(|sc| {
            let (tx, rx) = std::sync::mpsc::channel();
            let worker = sc.spawn(move || {
                let out = match &pool {
                    Some(p) => p.install(|| s.loaded.render(settings)),
                    None => s.loaded.render(settings),
                };
                let _ = tx.send(());
                out
            });
            let mut signal: Option<PyErr> = None;
            loop {
                match rx.recv_timeout(Duration::from_millis(50)) {
                    Ok(()) | Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => break,
                    Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {
                        if signal.is_none()
                            && let Err(e) = Python::attach(|py| py.check_signals())
                        {
                            signal = Some(e);
                            cancel.store(true, Ordering::SeqCst);
                        }
                    }
                }
            }
            (worker.join(), signal)
        })
    });
    let out = result.map_err(|p| {
        let msg = p
            .downcast_ref::<String>()
            .cloned()
            .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_default();
        PyRuntimeError::new_err(format!("the renderer panicked: {msg}"))
    })?;
    if let Some(e) = signal
        && (out.spp == 0 || !e.is_instance_of::<PyKeyboardInterrupt>(py))
    {
        // Nothing to return, or not a Ctrl-C: the handler's exception goes on.
        return Err(e);
    }
    let requested = settings.samples.count().map(|n| n as u32);
    let stats = &out.stats;
    Ok((
        image_array(py, out.image)?,
        out.spp,
        requested,
        settings.seed,
        out.interrupted,
        stats.wall.as_secs_f64(),
        stats.nonfinite,
    ))
}

// ---------------------------------------------------------------------------------------------
// Images.

/// Writes an (H, W, 3|4) image: a float32 EXR (RGB or RGBA, `attributes` as header strings) or
/// an 8-bit sRGB PNG, by the extension of `path`; atomically (temporary file, then rename).
#[pyfunction]
#[pyo3(signature = (path, img, attributes=None))]
fn _write(
    py: Python<'_>,
    path: PathBuf,
    img: &Bound<'_, PyAny>,
    attributes: Option<Vec<(String, String)>>,
) -> PyResult<()> {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    if ext != "exr" && ext != "png" {
        return Err(value_error(format!(
            "'{}': luz writes .exr (linear float32) and .png (8-bit sRGB preview)",
            path.display()
        )));
    }
    let img = image(img, "img")?;
    let attrs = attributes.unwrap_or_default();
    py.detach(|| {
        if ext == "exr" {
            luz_render::image_io::write_exr(
                &path,
                &img,
                img.channels == 4,
                luz_render::film::ComponentFormat::Float32,
                &attrs,
            )
        } else {
            luz_render::image_io::write_png(&path, &img)
        }
    })
    .map_err(PyOSError::new_err)
}

/// Reads the first RGB(A) layer of an EXR as an (H, W, 4) float32 array (alpha 1 where the file
/// has none).
#[pyfunction]
fn read<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyAny>> {
    let img = py
        .detach(|| luz_render::image_io::read_exr(&path))
        .map_err(PyOSError::new_err)?;
    image_array(py, img)
}

/// The verdict of `bias_test`: a Welch t-test per block and channel at a familywise level
/// `alpha` (Bonferroni), as luz's Rust tests against Mitsuba use it.
#[pyclass(module = "luz", frozen, get_all)]
struct BiasReport {
    /// True when no (block, channel) test fell below alpha / tests.
    passed: bool,
    /// Familywise significance level.
    alpha: f64,
    /// Number of (block, channel) tests.
    tests: usize,
    /// Failed tests: (block x, block y, channel, p, mean of the renders, mean of the reference).
    failures: Vec<(usize, usize, usize, f64, f64, f64)>,
    /// Smallest p-value over all tests.
    min_p: f64,
    /// Where it was: (block x, block y, channel).
    min_at: (usize, usize, usize),
    /// Side of the blocks in pixels.
    block: u32,
}

#[pymethods]
impl BiasReport {
    fn __repr__(&self) -> String {
        format!(
            "<luz.BiasReport {}: {} of {} block tests below α/{} = {:.2e}, min p {:.3e} at {:?}>",
            if self.passed { "passed" } else { "FAILED" },
            self.failures.len(),
            self.tests,
            self.tests,
            self.alpha / self.tests as f64,
            self.min_p,
            self.min_at
        )
    }
}

/// Tests whether independent renders (a sequence of at least two (H, W, 3|4) arrays, e.g. luz
/// renders with different seeds) and independent reference renders (at least two, e.g.
/// Mitsuba's with different seeds) have the same mean in every `blocks`×`blocks` pixel block
/// and RGB channel: `luz_validate::bias_test`, the verdict of luz's tests against Mitsuba.
#[pyfunction]
#[pyo3(signature = (renders, reference, blocks=16, alpha=0.01))]
fn bias_test(
    py: Python<'_>,
    renders: Vec<Bound<'_, PyAny>>,
    reference: Vec<Bound<'_, PyAny>>,
    blocks: i64,
    alpha: f64,
) -> PyResult<BiasReport> {
    let block = u32::try_from(blocks)
        .ok()
        .filter(|&b| b >= 1)
        .ok_or_else(|| value_error(format!("blocks must be at least 1 pixel, got {blocks}")))?;
    if !(alpha > 0.0 && alpha < 1.0) {
        return Err(value_error(format!("alpha must be in (0, 1), got {alpha}")));
    }
    let load = |xs: &[Bound<'_, PyAny>], name: &str| -> PyResult<Vec<Image>> {
        if xs.len() < 2 {
            return Err(value_error(format!(
                "{name} needs at least two independent images (different seeds), got {}",
                xs.len()
            )));
        }
        xs.iter()
            .enumerate()
            .map(|(k, x)| image(x, &format!("{name}[{k}]")))
            .collect()
    };
    let a = load(&renders, "renders")?;
    let b = load(&reference, "reference")?;
    let (w, h) = (a[0].width, a[0].height);
    if let Some(x) = a.iter().chain(&b).find(|x| (x.width, x.height) != (w, h)) {
        return Err(value_error(format!(
            "all images must have the same size: {}x{} and {}x{}",
            w, h, x.width, x.height
        )));
    }
    if block > w || block > h {
        return Err(value_error(format!(
            "blocks of {block} pixels do not fit a {w}x{h} image"
        )));
    }
    let report = py.detach(|| {
        let ba: Vec<_> = a
            .iter()
            .map(|x| luz_validate::block_means(x, block))
            .collect();
        let bb: Vec<_> = b
            .iter()
            .map(|x| luz_validate::block_means(x, block))
            .collect();
        luz_validate::bias_test(&ba, &bb, alpha)
    });
    Ok(BiasReport {
        passed: report.passed(),
        alpha: report.alpha,
        tests: report.tests,
        failures: report.failures,
        min_p: report.min_p,
        min_at: report.min_at,
        block,
    })
}

// ---------------------------------------------------------------------------------------------
// BSDFs.

/// A BSDF loaded from XML (`load_bsdf`), queried in luz's local shading frame (z = normal;
/// wi towards the previous vertex, wo the other direction; both pointing away from the
/// surface). `eval` is f(wi, wo) WITHOUT the cosine (Mitsuba's `eval` includes |cos θo|).
#[pyclass(module = "luz", frozen)]
struct Bsdf {
    bsdf: Arc<dyn luz_core::bsdf::Bsdf>,
    xml: String,
}

/// Samples drawn by `Bsdf.sample`: arrays with one row per draw.
#[pyclass(module = "luz", frozen, get_all)]
struct BsdfSamples {
    /// Sampled directions (N, 3); zero where `valid` is False.
    wo: Py<PyAny>,
    /// f·|cos θo|/pdf (N, 3); for a delta lobe the lobe's weight; zero where not valid.
    weight: Py<PyAny>,
    /// Solid-angle density of `wo` (N,); for delta lobes the probability of the lobe.
    pdf: Py<PyAny>,
    /// Relative index of refraction along `wo` (N,); 1 for reflection.
    eta: Py<PyAny>,
    /// Flags of the lobe sampled (N,) uint32; names in `luz.BSDF_FLAGS`.
    lobe: Py<PyAny>,
    /// False where the model drew no sample (e.g. wi below a one-sided surface).
    valid: Py<PyAny>,
}

fn chi2_dict<'py>(
    py: Python<'py>,
    theta: f64,
    c: &luz_validate::bsdf::Chi2Result,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("theta_i", theta)?;
    d.set_item("p_value", c.p_value)?;
    d.set_item("statistic", c.statistic)?;
    d.set_item("dof", c.dof)?;
    d.set_item("pdf_integral", c.pdf_integral)?;
    d.set_item("smooth_fraction", c.smooth_fraction)?;
    d.set_item("note", c.note.clone())?;
    Ok(d)
}

fn reciprocity_dict<'py>(
    py: Python<'py>,
    r: &luz_validate::bsdf::ReciprocityReport,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("worst", r.worst)?;
    d.set_item("pairs", r.pairs)?;
    d.set_item("worst_case", r.worst_case.clone())?;
    Ok(d)
}

fn scan_dict<'py>(
    py: Python<'py>,
    s: &luz_validate::bsdf::ScanReport,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("failures", s.failures())?;
    d.set_item("bad_eval", s.bad_eval)?;
    d.set_item("bad_pdf", s.bad_pdf)?;
    d.set_item("bad_sample", s.bad_sample)?;
    d.set_item("evals", s.evals)?;
    d.set_item("samples", s.samples)?;
    d.set_item("first", s.first.clone())?;
    Ok(d)
}

fn albedo_arrays<'py>(
    py: Python<'py>,
    table: &[([f64; 3], [f64; 3])],
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let n = table.len();
    let m: Vec<f64> = table.iter().flat_map(|(m, _)| *m).collect();
    let e: Vec<f64> = table.iter().flat_map(|(_, e)| *e).collect();
    let to = |v: Vec<f64>| -> PyResult<Bound<'py, PyAny>> {
        Ok(Array2::from_shape_vec((n, 3), v)
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))?
            .into_pyarray(py)
            .into_any())
    };
    Ok((to(m)?, to(e)?))
}

fn positive(n: i64, name: &str, min: i64) -> PyResult<usize> {
    if n < min {
        return Err(value_error(format!(
            "{name} must be at least {min}, got {n}"
        )));
    }
    Ok(n as usize)
}

fn seed_of(seed: i64) -> PyResult<u64> {
    u64::try_from(seed).map_err(|_| value_error(format!("seed must be ≥ 0, got {seed}")))
}

#[pymethods]
impl Bsdf {
    /// The lobes the model has, by name (as `luz bsdf` prints them).
    #[getter]
    fn flags(&self) -> Vec<&'static str> {
        luz_validate::bsdf::flag_names(self.bsdf.flags())
    }

    /// The lobes as bits (see `luz.BSDF_FLAGS`).
    #[getter]
    fn flag_bits(&self) -> u32 {
        self.bsdf.flags().0
    }

    /// The XML the BSDF was loaded from.
    #[getter]
    fn xml(&self) -> String {
        self.xml.clone()
    }

    fn __repr__(&self) -> String {
        format!(
            "<luz.Bsdf {}>",
            self.xml.split_whitespace().collect::<Vec<_>>().join(" ")
        )
    }

    /// f(wi, wo) per row, WITHOUT the cosine: an (N, 3) float32 array of RGB values in sr⁻¹.
    /// `wi`, `wo`: (N, 3) unit vectors in the local frame (z = normal), or one (3,) vector used
    /// for every row. `uv`: texture coordinates (N, 2) or (2,). `mode`: "radiance" or
    /// "importance" (refraction's η² factor).
    #[pyo3(signature = (wi, wo, uv=None, mode="radiance"))]
    fn eval<'py>(
        &self,
        py: Python<'py>,
        wi: &Bound<'py, PyAny>,
        wo: &Bound<'py, PyAny>,
        uv: Option<&Bound<'py, PyAny>>,
        mode: &str,
    ) -> PyResult<Bound<'py, PyAny>> {
        let ctx = context(mode)?;
        let (wi, wo, uv) = (directions(wi, "wi")?, directions(wo, "wo")?, uvs(uv)?);
        let mut args = vec![(&wi, "wi"), (&wo, "wo")];
        if let Some(u) = &uv {
            args.push((u, "uv"));
        }
        let n = common_len(&args)?;
        let b = &*self.bsdf;
        let out: Vec<f32> = py.detach(|| {
            (0..n)
                .flat_map(|i| {
                    let f = b.eval(
                        &ctx,
                        &shading_point(&uv, i),
                        vec3(wi.get(i)),
                        vec3(wo.get(i)),
                    );
                    [f.x, f.y, f.z]
                })
                .collect()
        });
        Ok(Array2::from_shape_vec((n, 3), out)
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))?
            .into_pyarray(py)
            .into_any())
    }

    /// The solid-angle density of sampling wo given wi, per row: an (N,) float32 array (0 for
    /// delta lobes). Arguments as for `eval`.
    #[pyo3(signature = (wi, wo, uv=None, mode="radiance"))]
    fn pdf<'py>(
        &self,
        py: Python<'py>,
        wi: &Bound<'py, PyAny>,
        wo: &Bound<'py, PyAny>,
        uv: Option<&Bound<'py, PyAny>>,
        mode: &str,
    ) -> PyResult<Bound<'py, PyAny>> {
        let ctx = context(mode)?;
        let (wi, wo, uv) = (directions(wi, "wi")?, directions(wo, "wo")?, uvs(uv)?);
        let mut args = vec![(&wi, "wi"), (&wo, "wo")];
        if let Some(u) = &uv {
            args.push((u, "uv"));
        }
        let n = common_len(&args)?;
        let b = &*self.bsdf;
        let out: Vec<f32> = py.detach(|| {
            (0..n)
                .map(|i| {
                    b.pdf(
                        &ctx,
                        &shading_point(&uv, i),
                        vec3(wi.get(i)),
                        vec3(wo.get(i)),
                    )
                })
                .collect()
        });
        Ok(Array1::from_vec(out).into_pyarray(py).into_any())
    }

    /// Draws wo given wi per row: `u1` (N,) picks the lobe, `u2` (N, 2) the direction, both in
    /// [0, 1] (a single value / pair is used for every row). Returns `BsdfSamples`.
    #[pyo3(signature = (wi, u1, u2, uv=None, mode="radiance"))]
    fn sample<'py>(
        &self,
        py: Python<'py>,
        wi: &Bound<'py, PyAny>,
        u1: &Bound<'py, PyAny>,
        u2: &Bound<'py, PyAny>,
        uv: Option<&Bound<'py, PyAny>>,
        mode: &str,
    ) -> PyResult<BsdfSamples> {
        let ctx = context(mode)?;
        let wi = directions(wi, "wi")?;
        let u1 = {
            let a = floats(u1, "u1", true)?;
            let shape = a.shape().to_vec();
            let one = match shape.as_slice() {
                [] => true,
                [_] => false,
                _ => {
                    return Err(value_error(format!(
                        "u1 must have shape (N,) or be a number, got {shape:?}"
                    )));
                }
            };
            let data: Vec<f32> = a.iter().copied().collect();
            Rows {
                n: data.len(),
                data,
                width: 1,
                one,
            }
        };
        unit_interval(&u1, "u1")?;
        let u2 = rows(u2, "u2", 2)?;
        unit_interval(&u2, "u2")?;
        let uv = uvs(uv)?;
        let mut args = vec![(&wi, "wi"), (&u1, "u1"), (&u2, "u2")];
        if let Some(u) = &uv {
            args.push((u, "uv"));
        }
        let n = common_len(&args)?;
        let b = &*self.bsdf;
        let (wo, weight, pdf, eta, lobe, valid) = py.detach(|| {
            let mut wo = Vec::with_capacity(3 * n);
            let mut weight = Vec::with_capacity(3 * n);
            let (mut pdf, mut eta, mut lobe, mut valid) = (
                Vec::with_capacity(n),
                Vec::with_capacity(n),
                Vec::with_capacity(n),
                Vec::with_capacity(n),
            );
            for i in 0..n {
                let u = u2.get(i);
                match b.sample(
                    &ctx,
                    &shading_point(&uv, i),
                    vec3(wi.get(i)),
                    u1.get(i)[0],
                    Vec2::new(u[0], u[1]),
                ) {
                    Some(s) => {
                        wo.extend([s.wo.x, s.wo.y, s.wo.z]);
                        weight.extend([s.weight.x, s.weight.y, s.weight.z]);
                        pdf.push(s.pdf);
                        eta.push(s.eta);
                        lobe.push(s.lobe.0);
                        valid.push(true);
                    }
                    None => {
                        wo.extend([0.0; 3]);
                        weight.extend([0.0; 3]);
                        pdf.push(0.0);
                        eta.push(1.0);
                        lobe.push(0);
                        valid.push(false);
                    }
                }
            }
            (wo, weight, pdf, eta, lobe, valid)
        });
        let err = |e: numpy::ndarray::ShapeError| PyRuntimeError::new_err(e.to_string());
        Ok(BsdfSamples {
            wo: Array2::from_shape_vec((n, 3), wo)
                .map_err(err)?
                .into_pyarray(py)
                .into_any()
                .unbind(),
            weight: Array2::from_shape_vec((n, 3), weight)
                .map_err(err)?
                .into_pyarray(py)
                .into_any()
                .unbind(),
            pdf: Array1::from_vec(pdf).into_pyarray(py).into_any().unbind(),
            eta: Array1::from_vec(eta).into_pyarray(py).into_any().unbind(),
            lobe: Array1::from_vec(lobe).into_pyarray(py).into_any().unbind(),
            valid: Array1::from_vec(valid).into_pyarray(py).into_any().unbind(),
        })
    }

    /// Directional albedo ∫ f |cos θo| dωo by sampling (delta lobes included), for incidence
    /// θi in degrees from the normal (azimuth 0): one angle, a sequence, or None for the angles
    /// of `luz bsdf`'s table. Returns (mean, standard error): arrays of shape (3,) for one
    /// angle, (K, 3) for K angles. The k-th angle uses seed + k, as `luz bsdf` does, so the
    /// numbers equal its table for the same samples and seed.
    #[pyo3(signature = (theta_i=None, samples=100_000, seed=0))]
    fn albedo<'py>(
        &self,
        py: Python<'py>,
        theta_i: Option<&Bound<'py, PyAny>>,
        samples: i64,
        seed: i64,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let samples = positive(samples, "samples", 2)?;
        let seed = seed_of(seed)?;
        let (thetas, scalar) = match theta_i {
            None => (luz_validate::bsdf::ALBEDO_THETAS.to_vec(), false),
            Some(t) => {
                let a = floats(t, "theta_i", true)?;
                if a.ndim() > 1 {
                    return Err(value_error(format!(
                        "theta_i must be a number or a 1-D sequence of degrees, got shape {:?}",
                        a.shape()
                    )));
                }
                (a.iter().map(|&v| v as f64).collect(), a.ndim() == 0)
            }
        };
        let b = &*self.bsdf;
        let table = py.detach(|| luz_validate::bsdf::albedo_table(b, &thetas, samples, seed));
        let (m, e) = albedo_arrays(py, &table)?;
        if scalar {
            let first = |a: Bound<'py, PyAny>| a.get_item(0);
            return Ok((first(m)?, first(e)?));
        }
        Ok((m, e))
    }

    /// Pearson's χ² test that `sample` draws directions with the density `pdf` at incidence
    /// (θi, φi) in degrees (φi None: the azimuth `luz bsdf` uses, 0.4 rad), over a grid of
    /// `res` × 2·`res` cells: dict of p_value, statistic, dof, pdf_integral (∫pdf over the
    /// sphere), smooth_fraction and note.
    #[pyo3(signature = (theta_i, phi_i=None, samples=40_000, res=10, seed=0))]
    fn chi2<'py>(
        &self,
        py: Python<'py>,
        theta_i: f64,
        phi_i: Option<f64>,
        samples: i64,
        res: i64,
        seed: i64,
    ) -> PyResult<Bound<'py, PyDict>> {
        if !theta_i.is_finite() || phi_i.is_some_and(|p| !p.is_finite()) {
            return Err(value_error("theta_i and phi_i must be finite"));
        }
        let params = luz_validate::bsdf::Chi2Params {
            samples: positive(samples, "samples", 100)?,
            res: positive(res, "res", 2)?,
            ..Default::default()
        };
        let seed = seed_of(seed)?;
        let phi = phi_i.map_or(luz_validate::bsdf::CHI2_PHI, f64::to_radians);
        let b = &*self.bsdf;
        let wi = luz_validate::bsdf::direction(theta_i, phi);
        let r = py.detach(|| luz_validate::bsdf::chi2_test(b, wi, seed, &params));
        chi2_dict(py, theta_i, &r)
    }

    /// max relative |f(wi, wo) − f(wo, wi)| over random pairs in the upper hemisphere: dict of
    /// worst, pairs (with a non-zero value) and worst_case.
    #[pyo3(signature = (pairs=100_000, seed=0))]
    fn reciprocity<'py>(
        &self,
        py: Python<'py>,
        pairs: i64,
        seed: i64,
    ) -> PyResult<Bound<'py, PyDict>> {
        let pairs = positive(pairs, "pairs", 1)?;
        let seed = seed_of(seed)?;
        let b = &*self.bsdf;
        let r = py.detach(|| luz_validate::bsdf::reciprocity(b, pairs, seed));
        reciprocity_dict(py, &r)
    }

    /// Counts NaN, infinite and negative results of eval, pdf and sample over a grid of
    /// directions (cos θ down to 1e-7, both hemispheres): dict of failures, bad_eval, bad_pdf,
    /// bad_sample, evals, samples and the first few failures described.
    #[pyo3(signature = (grid=12, seed=0))]
    fn scan<'py>(&self, py: Python<'py>, grid: i64, seed: i64) -> PyResult<Bound<'py, PyDict>> {
        let grid = positive(grid, "grid", 2)?;
        let seed = seed_of(seed)?;
        let b = &*self.bsdf;
        let r = py.detach(|| luz_validate::bsdf::scan(b, grid, seed));
        scan_dict(py, &r)
    }

    /// Everything `luz bsdf` prints, as numbers: dict of flags, albedo (theta_i, mean, stderr
    /// arrays), reciprocity, chi2 (a list, one dict per θi; empty for delta-only models) and
    /// scan.
    #[pyo3(signature = (samples=100_000, seed=0))]
    fn check<'py>(&self, py: Python<'py>, samples: i64, seed: i64) -> PyResult<Bound<'py, PyDict>> {
        let samples = positive(samples, "samples", 2)?;
        let seed = seed_of(seed)?;
        let b = &*self.bsdf;
        let r = py.detach(|| luz_validate::bsdf::report(b, samples, seed));
        let d = PyDict::new(py);
        d.set_item("flags", luz_validate::bsdf::flag_names(r.flags))?;
        let albedo = PyDict::new(py);
        let table: Vec<_> = r.albedo.iter().map(|(_, m, e)| (*m, *e)).collect();
        let (m, e) = albedo_arrays(py, &table)?;
        let thetas: Vec<f64> = r.albedo.iter().map(|(t, _, _)| *t).collect();
        albedo.set_item("theta_i", Array1::from_vec(thetas).into_pyarray(py))?;
        albedo.set_item("mean", m)?;
        albedo.set_item("stderr", e)?;
        d.set_item("albedo", albedo)?;
        d.set_item("reciprocity", reciprocity_dict(py, &r.reciprocity)?)?;
        let chi2 = PyList::empty(py);
        for (t, c) in &r.chi2 {
            chi2.append(chi2_dict(py, *t, c)?)?;
        }
        d.set_item("chi2", chi2)?;
        d.set_item("scan", scan_dict(py, &r.scan)?)?;
        Ok(d)
    }
}

/// Builds one `<bsdf>` element given as XML text (nested BSDFs included), e.g.
/// `load_bsdf('<bsdf type="ward"><string name="variant" value="ward-duer"/></bsdf>')`. Raises
/// `SceneError` with "<bsdf>:line:col".
#[pyfunction]
fn load_bsdf(py: Python<'_>, xml: &str) -> PyResult<Bsdf> {
    let bsdf = luz_scene::load_bsdf_str(xml).map_err(|e| scene_error(py, e))?;
    Ok(Bsdf {
        bsdf,
        xml: xml.to_string(),
    })
}

/// Builds the `<bsdf id="id">` of a scene file (its `<default>`s and `defines` apply).
#[pyfunction]
#[pyo3(signature = (path, id, **defines))]
fn load_bsdf_file(
    py: Python<'_>,
    path: PathBuf,
    id: &str,
    defines: Option<&Bound<'_, PyDict>>,
) -> PyResult<Bsdf> {
    let d = self::defines(defines)?;
    let bsdf = luz_scene::load_bsdf_file(&path, id, &d).map_err(|e| scene_error(py, e))?;
    Ok(Bsdf {
        bsdf,
        xml: format!("<bsdf id=\"{id}\"> of {}", path.display()),
    })
}

/// Every BSDF type luz registers (the names scene files use), in registry order.
#[pyfunction]
fn bsdf_names() -> Vec<&'static str> {
    luz_validate::bsdf::registered_names()
}

#[pymodule]
fn _luz(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("SceneError", m.py().get_type::<SceneError>())?;
    let flags = PyDict::new(m.py());
    for (f, name) in luz_validate::bsdf::FLAG_NAMES {
        flags.set_item(*name, f.0)?;
    }
    flags.set_item("delta", BsdfFlags::DELTA.0)?;
    flags.set_item("smooth", BsdfFlags::SMOOTH.0)?;
    m.add("BSDF_FLAGS", flags)?;
    m.add_class::<Scene>()?;
    m.add_class::<Bsdf>()?;
    m.add_class::<BsdfSamples>()?;
    m.add_class::<BiasReport>()?;
    m.add_function(wrap_pyfunction!(load_file, m)?)?;
    m.add_function(wrap_pyfunction!(load_string, m)?)?;
    m.add_function(wrap_pyfunction!(_render, m)?)?;
    m.add_function(wrap_pyfunction!(_write, m)?)?;
    m.add_function(wrap_pyfunction!(read, m)?)?;
    m.add_function(wrap_pyfunction!(bias_test, m)?)?;
    m.add_function(wrap_pyfunction!(load_bsdf, m)?)?;
    m.add_function(wrap_pyfunction!(load_bsdf_file, m)?)?;
    m.add_function(wrap_pyfunction!(bsdf_names, m)?)?;
    Ok(())
}
