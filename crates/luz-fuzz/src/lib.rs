//! Fuzz harnesses: one function per input format that feeds arbitrary bytes to the real loader.
//!
//! The cargo-fuzz targets in `fuzz/fuzz_targets/` call these, and so does the corpus replay test
//! (`tests/replay.rs`), so a finding reproduces under plain `cargo test` once it is moved into
//! `fuzz/regressions/<target>/`.
//!
//! Contract: on bad input a loader returns `Err` (a clear message), which is fine; a panic, an
//! abort, a hang or a memory blow-up is a finding. Where a loader takes a path only, the bytes are
//! written to a scratch file (one directory per process, one file per call) with the extension
//! that selects the format, and the path-based API is called, exactly as the CLI would.

use std::io::Write;
use std::path::{Path, PathBuf};

use glam::Vec2;
use luz_core::texture::Texture;
use luz_textures::UvTransform;
use luz_textures::bitmap::{Bitmap, Filter, Wrap};

/// What a harness reports: `Err` is a rejected input (not a finding), `Ok` an accepted one.
pub type Outcome = Result<(), String>;

/// A harness: bytes in, accepted or rejected out; it panics only on a finding.
pub type Harness = fn(&[u8]) -> Outcome;

/// Every fuzz target by its directory name under `fuzz/corpus/` and `fuzz/regressions/`.
pub const TARGETS: &[(&str, Harness)] = &[
    ("scene_xml", scene_xml),
    ("obj", obj),
    ("ply", ply),
    ("texture", texture),
    ("cli_args", cli_args),
];

/// The harness of a target name (see [`TARGETS`]).
pub fn harness(name: &str) -> Option<Harness> {
    TARGETS.iter().find(|(n, _)| *n == name).map(|(_, h)| *h)
}

/// The directory that relative file names in a fuzzed scene resolve against: the repository's
/// `scenes/`, so seeds taken from there find their meshes and textures.
pub fn scenes_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes")
}

/// A Mitsuba 3 XML scene given as text, loaded with `luz_scene::load_str` (no `-D` defines).
/// Bytes that are not UTF-8 are rejected as `luz_scene::load_file` rejects them.
pub fn scene_xml(data: &[u8]) -> Outcome {
    let text = std::str::from_utf8(data).map_err(|e| format!("not UTF-8: {e}"))?;
    let loaded =
        luz_scene::load_str(text, "<fuzz>", &scenes_dir(), &[]).map_err(|e| e.to_string())?;
    // The loader's promise to the renderer: a film with pixels and a crop window inside it.
    let f = &loaded.sensor.film;
    assert!(
        f.width > 0 && f.height > 0,
        "empty film {}x{}",
        f.width,
        f.height
    );
    assert!(
        f.crop_width > 0
            && f.crop_height > 0
            && u64::from(f.crop_x) + u64::from(f.crop_width) <= u64::from(f.width)
            && u64::from(f.crop_y) + u64::from(f.crop_height) <= u64::from(f.height),
        "crop window {}+{}x{}+{} outside the {}x{} film",
        f.crop_width,
        f.crop_x,
        f.crop_height,
        f.crop_y,
        f.width,
        f.height
    );
    Ok(())
}

/// A Wavefront OBJ file, read with `read_obj` (both settings of `flip_tex_coords`).
pub fn obj(data: &[u8]) -> Outcome {
    let file = Scratch::write("obj", data)?;
    for flip in [true, false] {
        let mesh = luz_shapes::readers::obj::read_obj(file.path(), flip)?;
        check_mesh(&mesh);
    }
    Ok(())
}

/// A Stanford PLY file (ASCII or binary), read with `read_ply`.
pub fn ply(data: &[u8]) -> Outcome {
    let file = Scratch::write("ply", data)?;
    let mesh = luz_shapes::readers::ply::read_ply(file.path(), false)?;
    check_mesh(&mesh);
    Ok(())
}

/// An image texture: OpenEXR when the bytes start with the EXR magic number, JPEG when they
/// start with the JPEG SOI marker, PNG otherwise (the loader picks the decoder by extension).
/// An accepted image is also looked up as a `bitmap` with every filter and wrap mode.
pub fn texture(data: &[u8]) -> Outcome {
    let ext = if data.starts_with(&[0x76, 0x2f, 0x31, 0x01]) {
        "exr"
    } else if data.starts_with(&[0xff, 0xd8]) {
        "jpg"
    } else {
        "png"
    };
    let file = Scratch::write(ext, data)?;
    let image = luz_textures::image::load(file.path(), false)?;
    let texels = image.width as usize * image.height as usize;
    assert_eq!(
        image.data.len(),
        texels,
        "texel count is not width x height"
    );
    look_up(image);
    Ok(())
}

/// Looks an image up as a `bitmap` texture at the corners, the centre and outside [0, 1]², with
/// both filters and all wrap modes; every value must be finite and non-negative (the loader
/// rejects other texels).
fn look_up(image: luz_textures::image::RgbImage) {
    let uvs = [
        Vec2::ZERO,
        Vec2::ONE,
        Vec2::splat(0.5),
        Vec2::new(-0.25, 1.75),
        Vec2::new(1e9, -1e9),
    ];
    for filter in [Filter::Nearest, Filter::Bilinear] {
        for wrap in [Wrap::Repeat, Wrap::Mirror, Wrap::Clamp] {
            let bitmap = Bitmap::new(image.clone(), filter, wrap, UvTransform::IDENTITY);
            for uv in uvs {
                let c = bitmap.eval(uv);
                assert!(
                    c.is_finite() && c.min_element() >= 0.0,
                    "bitmap lookup at {uv} gave {c}"
                );
                assert!(bitmap.eval_1(uv).is_finite(), "scalar lookup at {uv}");
            }
        }
    }
}

/// What both mesh readers promise (their `validate`): triangles, finite attributes, per-vertex
/// arrays as long as the positions and indices inside them.
fn check_mesh(mesh: &luz_shapes::readers::MeshData) {
    let n = mesh.positions.len();
    assert!(!mesh.triangles.is_empty(), "accepted mesh has no triangles");
    assert!(mesh.positions.iter().all(|p| p.is_finite()));
    if let Some(normals) = &mesh.normals {
        assert_eq!(normals.len(), n, "normal count differs from vertex count");
        assert!(normals.iter().all(|v| v.is_finite()));
    }
    if let Some(uvs) = &mesh.uvs {
        assert_eq!(uvs.len(), n, "uv count differs from vertex count");
        assert!(uvs.iter().all(|v| v.is_finite()));
    }
    for t in &mesh.triangles {
        assert!(
            t.iter().all(|&i| (i as usize) < n),
            "triangle {t:?} indexes past {n} vertices"
        );
    }
}

/// A scratch file holding one input, in the system temp directory under a name of its own
/// (so parallel tests never share one); removed when dropped, and no folder is left behind.
struct Scratch(tempfile::NamedTempFile);

impl Scratch {
    fn write(ext: &str, data: &[u8]) -> Result<Scratch, String> {
        let mut f = tempfile::Builder::new()
            .prefix("luz-fuzz-")
            .suffix(&format!(".{ext}"))
            .tempfile()
            .map_err(|e| format!("cannot create a scratch file: {e}"))?;
        f.write_all(data)
            .and_then(|()| f.flush())
            .map_err(|e| format!("cannot write scratch file {}: {e}", f.path().display()))?;
        Ok(Scratch(f))
    }

    fn path(&self) -> &Path {
        self.0.path()
    }
}

/// The most arguments [`cli_args`] passes (clap's work grows with their count, not a finding).
const MAX_ARGS: usize = 256;

/// The CLI's argument parsing (`luz_cli::parse_args`): the bytes split at NUL into arguments
/// (not necessarily UTF-8, as a shell may pass), after the program name. An `Err` is a usage
/// error clap would print; a panic is a finding.
pub fn cli_args(data: &[u8]) -> Outcome {
    use std::os::unix::ffi::OsStrExt;
    let args = std::iter::once(std::ffi::OsString::from("luz")).chain(
        data.split(|&b| b == 0)
            .take(MAX_ARGS)
            .map(|a| std::ffi::OsStr::from_bytes(a).to_os_string()),
    );
    luz_cli::parse_args(args)
        .map(|_| ())
        .map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::Scratch;

    #[test]
    fn a_scratch_file_holds_its_input_and_is_gone_when_dropped() {
        let s = Scratch::write("obj", b"v 0 0 0\n").unwrap();
        let path = s.path().to_path_buf();
        assert_eq!(path.extension().and_then(|e| e.to_str()), Some("obj"));
        assert_eq!(std::fs::read(&path).unwrap(), b"v 0 0 0\n");
        drop(s);
        assert!(!path.exists(), "{} left behind", path.display());
    }
}
