//! Image buffers and their files: float EXR (linear) and an sRGB PNG preview.
//!
//! Files are written to a temporary sibling (`.NAME.PID.tmp`) and renamed into place, so a
//! failed or interrupted write never leaves a half-written file over a good one, and the
//! temporary file is removed on every error path (and by [`remove_temporary_files`] when a signal
//! ends the process). Files that belong together (an EXR and its PNG preview) are written as one
//! [`Transaction`]: both are written and checked before either is renamed into place, and a
//! failed rename puts back what was replaced.

use crate::film::ComponentFormat;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard};

/// Row-major float pixels.
#[derive(Clone, Debug)]
pub struct Image {
    pub width: u32,
    pub height: u32,
    pub channels: usize,
    pub data: Vec<f32>,
}

impl Image {
    pub fn pixel(&self, x: u32, y: u32) -> &[f32] {
        let i = (y as usize * self.width as usize + x as usize) * self.channels;
        &self.data[i..i + self.channels]
    }

    /// Mean of each of the first three channels, in f64.
    pub fn channel_means(&self) -> [f64; 3] {
        let mut m = [0.0f64; 3];
        for px in self.data.chunks(self.channels) {
            for c in 0..3 {
                m[c] += px[c] as f64;
            }
        }
        let n = (self.width * self.height) as f64;
        m.map(|v| v / n)
    }
}

/// Temporary files being written, so that [`remove_temporary_files`] (a signal handler's last act)
/// can remove them. A [`Transaction`] holds this lock while it renames its files into place, so
/// that such a handler cannot end the process between two renames.
static TEMPORARY: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn temporary() -> MutexGuard<'static, Vec<PathBuf>> {
    TEMPORARY.lock().unwrap_or_else(|e| e.into_inner())
}

/// Removes every temporary file a write of this process has open, and returns once no
/// [`Transaction`] is renaming files: for a signal handler that is about to end the process.
pub fn remove_temporary_files() {
    let mut t = temporary();
    for p in t.drain(..) {
        let _ = std::fs::remove_file(p);
    }
}

/// `.NAME.PID.suffix` beside `path`.
fn sibling(path: &Path, suffix: &str) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.{}.{suffix}", std::process::id()))
}

/// A temporary sibling of a file being written: removed when dropped (after a successful rename
/// there is nothing left to remove).
struct TempFile {
    path: PathBuf,
}

impl TempFile {
    fn new(target: &Path) -> Self {
        let path = sibling(target, "tmp");
        temporary().push(path.clone());
        TempFile { path }
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
        let mut t = temporary();
        if let Some(i) = t.iter().position(|q| *q == self.path) {
            t.swap_remove(i);
        }
    }
}

/// The directory `path` goes into ("." for a bare file name).
fn parent_of(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// Whether `path` can take an image: a regular file, a dangling symlink or nothing yet, in an
/// existing directory. Directories, devices, FIFOs and sockets are refused (renaming over
/// `/dev/null` as root would replace the device).
pub fn check_destination(path: &Path) -> Result<(), String> {
    let name = path.display();
    match std::fs::metadata(path) {
        Ok(m) if m.is_dir() => Err(format!("cannot write '{name}': it is a directory")),
        Ok(m) if !m.is_file() => Err(format!(
            "cannot write '{name}': it is not a regular file (a device, FIFO or socket); luz writes \
             images to regular files only"
        )),
        Ok(_) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            let dir = parent_of(path);
            match std::fs::metadata(dir) {
                Ok(m) if m.is_dir() => Ok(()),
                Ok(_) => Err(format!(
                    "cannot write '{name}': '{}' is not a directory",
                    dir.display()
                )),
                Err(e) => Err(format!(
                    "cannot write '{name}': its directory '{}': {e}",
                    dir.display()
                )),
            }
        }
        Err(e) => Err(format!("cannot write '{name}': {e}")),
    }
}

/// [`check_destination`] for each path, and a temporary file created and removed beside each:
/// run before a render, so that a read-only or missing directory is an error at once rather
/// than after hours of rendering.
pub fn check_writable(paths: &[PathBuf]) -> Result<(), String> {
    for p in paths {
        check_destination(p)?;
        let tmp = TempFile::new(p);
        std::fs::File::create(&tmp.path)
            .map_err(|e| format!("cannot write '{}': {e}", p.display()))?;
    }
    Ok(())
}

/// Refuses to write any of `outputs` that is the same file as one of `inputs` (the same device
/// and inode: hard links and symlinks included): `luz render s.exr` must not replace the scene
/// `s.exr` with its image. Outputs that do not exist yet cannot be an input.
pub fn refuse_overwriting(outputs: &[PathBuf], inputs: &[PathBuf]) -> Result<(), String> {
    for o in outputs {
        let Ok(om) = std::fs::metadata(o) else {
            continue;
        };
        for i in inputs {
            if std::fs::metadata(i).is_ok_and(|im| same_file(&om, &im, o, i)) {
                return Err(format!(
                    "refusing to write '{}': it is the input file '{}'; writing the image there \
                     would destroy it (name another output with -o)",
                    o.display(),
                    i.display()
                ));
            }
        }
    }
    Ok(())
}

#[cfg(unix)]
fn same_file(a: &std::fs::Metadata, b: &std::fs::Metadata, _: &Path, _: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    (a.dev(), a.ino()) == (b.dev(), b.ino())
}

#[cfg(not(unix))]
fn same_file(_: &std::fs::Metadata, _: &std::fs::Metadata, a: &Path, b: &Path) -> bool {
    matches!((a.canonicalize(), b.canonicalize()), (Ok(x), Ok(y)) if x == y)
}

/// Files written all or none: each is written to a temporary sibling by [`Transaction::stage`];
/// [`Transaction::commit`] then renames them all into place, or, if one rename fails, puts back
/// the files it had replaced. Dropping an uncommitted transaction removes its temporary files.
#[derive(Default)]
pub struct Transaction {
    staged: Vec<(PathBuf, TempFile)>,
}

impl Transaction {
    pub fn new() -> Self {
        Self::default()
    }

    /// Writes the new content of `path` with `write(temporary)`, and checks it is there. An
    /// error changes no file (and, the caller dropping the transaction, leaves none behind).
    pub fn stage(
        &mut self,
        path: &Path,
        write: impl FnOnce(&Path) -> Result<(), String>,
    ) -> Result<(), String> {
        self.stage_file(path, write)
            .map_err(|e| format!("{e}; no file was changed"))
    }

    fn stage_file(
        &mut self,
        path: &Path,
        write: impl FnOnce(&Path) -> Result<(), String>,
    ) -> Result<(), String> {
        check_destination(path)?;
        let tmp = TempFile::new(path);
        let name = path.display();
        write(&tmp.path).map_err(|e| format!("cannot write '{name}': {e}"))?;
        match std::fs::metadata(&tmp.path) {
            Ok(m) if m.is_file() && m.len() > 0 => {}
            Ok(_) => return Err(format!("cannot write '{name}': the written file is empty")),
            Err(e) => return Err(format!("cannot write '{name}': {e}")),
        }
        self.staged.push((path.to_path_buf(), tmp));
        Ok(())
    }

    /// Renames every staged file into place. On failure every file it had replaced is put back
    /// (the old file is hard-linked aside before each rename), so either all the new files are
    /// in place or none is and the old ones are untouched.
    pub fn commit(mut self) -> Result<(), String> {
        let staged = std::mem::take(&mut self.staged);
        for (p, _) in &staged {
            check_destination(p).map_err(|e| format!("{e}; no file was changed"))?;
        }
        // Dropped after the lock (declared before it): the temporary files' drops lock too.
        let _lock = temporary();
        let mut done: Vec<(&Path, Option<PathBuf>)> = Vec::new();
        for (path, tmp) in &staged {
            let backup = if std::fs::symlink_metadata(path).is_ok() {
                let b = sibling(path, "bak");
                let _ = std::fs::remove_file(&b);
                let kept =
                    std::fs::hard_link(path, &b).or_else(|_| std::fs::copy(path, &b).map(|_| ()));
                if let Err(e) = kept {
                    let _ = std::fs::remove_file(&b);
                    return Err(format!(
                        "cannot write '{}': cannot keep the old file aside while replacing it: {e}{}",
                        path.display(),
                        roll_back(&done)
                    ));
                }
                Some(b)
            } else {
                None
            };
            if let Err(e) = std::fs::rename(&tmp.path, path) {
                if let Some(b) = &backup {
                    let _ = std::fs::remove_file(b);
                }
                return Err(format!(
                    "cannot write '{}': {e}{}",
                    path.display(),
                    roll_back(&done)
                ));
            }
            done.push((path, backup));
        }
        for (_, b) in done {
            if let Some(b) = b {
                let _ = std::fs::remove_file(b);
            }
        }
        Ok(())
    }
}

/// Puts back the files `done` replaced (their backups) and removes those that were new; says
/// what it could not restore.
fn roll_back(done: &[(&Path, Option<PathBuf>)]) -> String {
    let mut lost = Vec::new();
    for (path, backup) in done.iter().rev() {
        let restored = match backup {
            Some(b) => std::fs::rename(b, path).is_ok(),
            None => std::fs::remove_file(path).is_ok(),
        };
        if !restored {
            lost.push(match backup {
                Some(b) => format!(
                    "'{}' (its old content is in '{}')",
                    path.display(),
                    b.display()
                ),
                None => format!("'{}'", path.display()),
            });
        }
    }
    if done.is_empty() {
        "; no file was changed".into()
    } else if lost.is_empty() {
        "; the files already replaced were put back: no file was changed".into()
    } else {
        format!("; could not put back {}", lost.join(", "))
    }
}

/// Writes `path` by `write(temporary)` to a temporary sibling, renamed into place on success
/// (a [`Transaction`] of one file).
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<(), String>,
) -> Result<(), String> {
    let mut t = Transaction::new();
    t.stage(path, write)?;
    t.commit()
}
/// Writes RGB or RGBA (as `channels` of the image says; `alpha` false drops it) with string
/// attributes in the header, atomically (see [`write_atomically`]).
pub fn write_exr(
    path: &Path,
    img: &Image,
    alpha: bool,
    format: ComponentFormat,
    attributes: &[(String, String)],
) -> Result<(), String> {
    write_atomically(path, |tmp| encode_exr(tmp, img, alpha, format, attributes))
}

/// Writes the EXR of [`write_exr`] to `tmp` directly (for a [`Transaction`]).
pub fn encode_exr(
    tmp: &Path,
    img: &Image,
    alpha: bool,
    format: ComponentFormat,
    attributes: &[(String, String)],
) -> Result<(), String> {
    use exr::prelude::*;
    let (w, h, ch) = (img.width as usize, img.height as usize, img.channels);
    let get = |x: usize, y: usize, c: usize| -> f32 {
        if c < ch {
            img.data[(y * w + x) * ch + c]
        } else {
            1.0
        }
    };
    let mut layer_attrs = LayerAttributes::named("");
    for (k, v) in attributes {
        layer_attrs.other.insert(
            Text::from(k.as_str()),
            AttributeValue::Text(Text::from(v.as_str())),
        );
    }
    let size = (w, h);
    let result = match (alpha, format) {
        (false, ComponentFormat::Float32) => Image::from_layer(Layer::new(
            size,
            layer_attrs,
            Encoding::FAST_LOSSLESS,
            SpecificChannels::rgb(|p: Vec2<usize>| {
                (get(p.0, p.1, 0), get(p.0, p.1, 1), get(p.0, p.1, 2))
            }),
        ))
        .write()
        .to_file(tmp),
        (true, ComponentFormat::Float32) => Image::from_layer(Layer::new(
            size,
            layer_attrs,
            Encoding::FAST_LOSSLESS,
            SpecificChannels::rgba(|p: Vec2<usize>| {
                (
                    get(p.0, p.1, 0),
                    get(p.0, p.1, 1),
                    get(p.0, p.1, 2),
                    get(p.0, p.1, 3),
                )
            }),
        ))
        .write()
        .to_file(tmp),
        (false, ComponentFormat::Float16) => Image::from_layer(Layer::new(
            size,
            layer_attrs,
            Encoding::FAST_LOSSLESS,
            SpecificChannels::rgb(|p: Vec2<usize>| {
                (
                    f16::from_f32(get(p.0, p.1, 0)),
                    f16::from_f32(get(p.0, p.1, 1)),
                    f16::from_f32(get(p.0, p.1, 2)),
                )
            }),
        ))
        .write()
        .to_file(tmp),
        (true, ComponentFormat::Float16) => Image::from_layer(Layer::new(
            size,
            layer_attrs,
            Encoding::FAST_LOSSLESS,
            SpecificChannels::rgba(|p: Vec2<usize>| {
                (
                    f16::from_f32(get(p.0, p.1, 0)),
                    f16::from_f32(get(p.0, p.1, 1)),
                    f16::from_f32(get(p.0, p.1, 2)),
                    f16::from_f32(get(p.0, p.1, 3)),
                )
            }),
        ))
        .write()
        .to_file(tmp),
    };
    result.map_err(|e| e.to_string())
}

/// Reads the first RGB(A) layer of an EXR as 4-channel f32 (alpha 1 when absent).
pub fn read_exr(path: &Path) -> Result<Image, String> {
    use exr::prelude::*;
    let img = read_first_rgba_layer_from_file(
        path,
        |res, _| {
            (
                res.width(),
                res.height(),
                vec![0.0f32; res.width() * res.height() * 4],
            )
        },
        |(w, _, buf), pos, (r, g, b, a): (f32, f32, f32, f32)| {
            let i = (pos.y() * *w + pos.x()) * 4;
            buf[i..i + 4].copy_from_slice(&[r, g, b, a]);
        },
    )
    .map_err(|e| format!("cannot read '{}': {e}", path.display()))?;
    let (w, h, data) = img.layer_data.channel_data.pixels;
    Ok(self::Image {
        width: w as u32,
        height: h as u32,
        channels: 4,
        data,
    })
}

/// Linear → sRGB transfer function (IEC 61966-2-1).
pub fn srgb_encode(v: f32) -> f32 {
    if v <= 0.003_130_8 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

/// Writes an 8-bit sRGB PNG preview (colours clipped to [0, 1], non-finite values black),
/// atomically.
pub fn write_png(path: &Path, img: &Image) -> Result<(), String> {
    write_atomically(path, |tmp| encode_png(tmp, img))
}

/// Writes the PNG of [`write_png`] to `tmp` directly (for a [`Transaction`]).
pub fn encode_png(tmp: &Path, img: &Image) -> Result<(), String> {
    let mut buf = image::RgbImage::new(img.width, img.height);
    for (x, y, px) in buf.enumerate_pixels_mut() {
        let p = img.pixel(x, y);
        *px = image::Rgb(std::array::from_fn(|c| {
            let v = if p[c].is_finite() { p[c] } else { 0.0 };
            (srgb_encode(v.clamp(0.0, 1.0)) * 255.0 + 0.5) as u8
        }));
    }
    buf.save_with_format(tmp, image::ImageFormat::Png)
        .map_err(|e| e.to_string())
}

/// The pixels of `img` that are not finite as stored in an EXR of `format` (float16 holds
/// magnitudes up to 65504, float32 up to 3.4e38; the alpha channel counts when written): how
/// many, and the first in row-major order.
pub fn nonfinite_pixels(
    img: &Image,
    alpha: bool,
    format: ComponentFormat,
) -> (u64, Option<(u32, u32)>) {
    let stored = |v: f32| match format {
        ComponentFormat::Float32 => v.is_finite(),
        ComponentFormat::Float16 => exr::prelude::f16::from_f32(v).is_finite(),
    };
    let n = if alpha {
        img.channels.min(4)
    } else {
        img.channels.min(3)
    };
    let mut count = 0;
    let mut first = None;
    for (i, px) in img.data.chunks(img.channels.max(1)).enumerate() {
        if !px[..n].iter().all(|&v| stored(v)) {
            count += 1;
            first.get_or_insert((i as u32 % img.width.max(1), i as u32 / img.width.max(1)));
        }
    }
    (count, first)
}

/// Reads the string attributes of an EXR header (for tests and tools).
pub fn read_exr_attributes(path: &Path) -> Result<Vec<(String, String)>, String> {
    let meta = exr::meta::MetaData::read_from_file(path, false)
        .map_err(|e| format!("cannot read '{}': {e}", path.display()))?;
    let mut out = Vec::new();
    for h in &meta.headers {
        for (k, v) in &h.own_attributes.other {
            if let exr::meta::attribute::AttributeValue::Text(t) = v {
                out.push((k.to_string(), t.to_string()));
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("luz-image-io-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn entries(d: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    fn write_text(text: &'static str) -> impl FnOnce(&Path) -> Result<(), String> {
        move |p: &Path| std::fs::write(p, text).map_err(|e| e.to_string())
    }

    #[test]
    fn a_transaction_replaces_all_its_files_or_none() {
        let d = dir("txn");
        let (a, b) = (d.join("out.exr"), d.join("out.png"));
        std::fs::write(&a, "old a").unwrap();
        // b is a directory: the transaction fails before touching a.
        std::fs::create_dir(&b).unwrap();
        let mut t = Transaction::new();
        t.stage(&a, write_text("new a")).unwrap();
        let e = t.stage(&b, write_text("new b")).unwrap_err();
        assert!(e.contains("is a directory"), "{e}");
        drop(t);
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "old a");
        assert_eq!(
            entries(&d),
            ["out.exr", "out.png"],
            "no temporary file left"
        );

        // b becomes a directory between staging and commit: a is put back.
        std::fs::remove_dir(&b).unwrap();
        let mut t = Transaction::new();
        t.stage(&a, write_text("new a")).unwrap();
        t.stage(&b, write_text("new b")).unwrap();
        std::fs::create_dir(&b).unwrap();
        std::fs::write(b.join("x"), "").unwrap();
        let e = t.commit().unwrap_err();
        assert!(
            e.contains("out.png") && e.contains("no file was changed"),
            "{e}"
        );
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "old a");
        assert_eq!(entries(&d), ["out.exr", "out.png"]);

        // A failing writer leaves nothing behind.
        std::fs::remove_dir_all(&b).unwrap();
        let e = write_atomically(&b, |_| Err("disk full".into())).unwrap_err();
        assert!(e.contains("disk full") && e.contains("out.png"), "{e}");
        assert_eq!(entries(&d), ["out.exr"]);

        let mut t = Transaction::new();
        t.stage(&a, write_text("new a")).unwrap();
        t.stage(&b, write_text("new b")).unwrap();
        t.commit().unwrap();
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "new a");
        assert_eq!(std::fs::read_to_string(&b).unwrap(), "new b");
        assert_eq!(entries(&d), ["out.exr", "out.png"], "no backup left");
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn a_roll_back_puts_back_the_replaced_files() {
        let d = dir("rollback");
        let (a, b) = (d.join("a.exr"), d.join("b.png"));
        std::fs::write(&a, "new a").unwrap();
        std::fs::write(sibling(&a, "bak"), "old a").unwrap();
        std::fs::write(&b, "new b").unwrap();
        let msg = roll_back(&[(&a, Some(sibling(&a, "bak"))), (&b, None)]);
        assert!(msg.contains("put back"), "{msg}");
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "old a");
        assert_eq!(entries(&d), ["a.exr"]);
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn outputs_that_are_inputs_are_refused() {
        let d = dir("same");
        let scene = d.join("s.exr");
        std::fs::write(&scene, "<scene/>").unwrap();
        let link = d.join("link.exr");
        std::fs::hard_link(&scene, &link).unwrap();
        let other = d.join("other.exr");
        std::fs::write(&other, "x").unwrap();
        let inputs = [scene.clone()];
        for o in [scene.clone(), link, d.join(".").join("s.exr")] {
            let e = refuse_overwriting(std::slice::from_ref(&o), &inputs).unwrap_err();
            assert!(e.contains("refusing") && e.contains("s.exr"), "{e}");
        }
        refuse_overwriting(&[other, d.join("new.exr")], &inputs).unwrap();
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn devices_and_missing_directories_are_not_destinations() {
        assert!(
            check_destination(Path::new("/dev/null"))
                .unwrap_err()
                .contains("regular file")
        );
        let e = check_destination(Path::new("/nonexistent-luz-dir/x.exr")).unwrap_err();
        assert!(e.contains("nonexistent-luz-dir"), "{e}");
        assert!(
            check_destination(Path::new("/"))
                .unwrap_err()
                .contains("directory")
        );
    }

    #[test]
    fn pixels_beyond_the_stored_format_are_counted() {
        let img = Image {
            width: 2,
            height: 2,
            channels: 4,
            data: vec![
                1.0,
                1.0,
                1.0,
                1.0, //
                1e5,
                1.0,
                1.0,
                1.0, // beyond float16
                1.0,
                1.0,
                1.0,
                f32::NAN, // alpha only
                f32::INFINITY,
                0.0,
                0.0,
                1.0,
            ],
        };
        assert_eq!(
            nonfinite_pixels(&img, false, ComponentFormat::Float32),
            (1, Some((1, 1)))
        );
        assert_eq!(
            nonfinite_pixels(&img, true, ComponentFormat::Float32),
            (2, Some((0, 1)))
        );
        assert_eq!(
            nonfinite_pixels(&img, false, ComponentFormat::Float16),
            (2, Some((1, 0)))
        );
        assert_eq!(
            nonfinite_pixels(&img, true, ComponentFormat::Float16),
            (3, Some((1, 0)))
        );
    }
}
