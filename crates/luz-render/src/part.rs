//! Part files and their merge: a render of some of a frame's sample indices, stored as the
//! film's sums so that parts add up exactly to the render of all their samples.
//!
//! A part is a float32 EXR of the crop window with the channels `sum.R`, `sum.G`, `sum.B`
//! (`sum.A` for an `rgba` film) holding Σw·L and `weight` holding Σw, and a header (text
//! attributes `luz:…`) saying what it belongs to and what it holds: the scene hash and `-D`
//! defines, resolution, crop window, filter, sampler, seed, total spp, the sample indices it
//! holds, luz's version, its render time and NaN count.
//!
//! Merging sums Σw·L and Σw over the parts (in f64, in the order of the parts' first sample, so
//! the order on the command line does not matter) and divides once: averaging normalized
//! images would be wrong wherever the filter spans several pixels, since Σw differs between
//! parts.

use crate::film::{Accumulator, ComponentFormat, FilmSpec, PixelFormat};
use crate::samples::{Ranges, part_range};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Marks a part file and its layout.
pub const FORMAT: &str = "luz-part/1";

/// What a part belongs to and what it holds (its EXR header).
#[derive(Clone, Debug, PartialEq)]
pub struct PartInfo {
    /// The scene file as given to `luz render` (information only: machines mount it apart).
    pub scene: String,
    /// `luz_validate::scene_hash`: the XML and every file it uses.
    pub scene_hash: String,
    /// The `-D` overrides, sorted by name, as `name="value"`, comma-separated.
    pub defines: String,
    pub width: u32,
    pub height: u32,
    /// x, y, width, height.
    pub crop: [u32; 4],
    pub filter: String,
    pub sample_border: bool,
    pub sampler: String,
    /// The scene's `sample_count`: the set size of an unbounded render.
    pub sample_count: u32,
    pub seed: u64,
    /// Samples per pixel of the whole render; `None` for an unbounded (time-budget) render.
    pub total: Option<u32>,
    /// Which parts of an unbounded (or `--part`) split this file holds, and of how many.
    pub parts: Option<(Vec<u32>, u32)>,
    /// The sample indices held.
    pub samples: Ranges,
    pub version: String,
    /// Render time (summed over merged parts).
    pub seconds: f64,
    /// Non-finite samples dropped.
    pub nonfinite: u64,
    /// Stopped by Ctrl-C before its range was done (any of the merged parts).
    pub interrupted: bool,
    pub alpha: bool,
    pub component_format: ComponentFormat,
}

impl PartInfo {
    /// The film fields of a part rendered from `film`; the caller fills in the rest.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        film: &FilmSpec,
        scene: String,
        scene_hash: String,
        defines: &[(String, String)],
        sampler: &crate::sensor::SamplerSpec,
        seed: u64,
        total: Option<u32>,
        parts: Option<(u32, u32)>,
    ) -> Self {
        PartInfo {
            scene,
            scene_hash,
            defines: format_defines(defines),
            width: film.width,
            height: film.height,
            crop: [film.crop_x, film.crop_y, film.crop_width, film.crop_height],
            filter: format!("{:?}", film.filter),
            sample_border: film.sample_border,
            sampler: format!("{:?}", sampler.kind),
            sample_count: sampler.sample_count,
            seed,
            total,
            parts: parts.map(|(k, n)| (vec![k], n)),
            samples: Ranges::new(),
            version: env!("CARGO_PKG_VERSION").to_string(),
            seconds: 0.0,
            nonfinite: 0,
            interrupted: false,
            alpha: film.pixel_format == PixelFormat::Rgba,
            component_format: film.component_format,
        }
    }

    /// What must be equal for two parts to belong to one render, as (what, value).
    fn identity(&self) -> Vec<(&'static str, String)> {
        vec![
            ("scene hash", self.scene_hash.clone()),
            ("-D defines", format!("[{}]", self.defines)),
            ("resolution", format!("{}x{}", self.width, self.height)),
            (
                "crop window",
                format!(
                    "{}x{} at ({}, {})",
                    self.crop[2], self.crop[3], self.crop[0], self.crop[1]
                ),
            ),
            ("filter", self.filter.clone()),
            ("sample_border", self.sample_border.to_string()),
            ("sampler", self.sampler.clone()),
            ("sampler sample_count", self.sample_count.to_string()),
            ("seed", self.seed.to_string()),
            ("total spp", total_str(self.total)),
            ("luz version", self.version.clone()),
            (
                "pixel format",
                if self.alpha { "rgba" } else { "rgb" }.into(),
            ),
            ("component format", format_component(self.component_format)),
        ]
    }

    /// The header attributes of a part file.
    pub fn to_attributes(&self) -> Vec<(String, String)> {
        let mut a = vec![
            ("luz:format", FORMAT.to_string()),
            ("luz:version", self.version.clone()),
            ("luz:scene", self.scene.clone()),
            ("luz:scene_hash", self.scene_hash.clone()),
            ("luz:defines", self.defines.clone()),
            ("luz:resolution", format!("{}x{}", self.width, self.height)),
            (
                "luz:crop",
                format!(
                    "{} {} {} {}",
                    self.crop[0], self.crop[1], self.crop[2], self.crop[3]
                ),
            ),
            ("luz:filter", self.filter.clone()),
            ("luz:sample_border", self.sample_border.to_string()),
            ("luz:sampler", self.sampler.clone()),
            ("luz:sample_count", self.sample_count.to_string()),
            ("luz:seed", self.seed.to_string()),
            ("luz:spp_total", total_str(self.total)),
            ("luz:samples", self.samples.to_string()),
            ("luz:spp", self.samples.count().to_string()),
            ("luz:render_seconds", format!("{:.3}", self.seconds)),
            ("luz:nonfinite", self.nonfinite.to_string()),
            ("luz:interrupted", self.interrupted.to_string()),
            (
                "luz:pixel_format",
                if self.alpha { "rgba" } else { "rgb" }.into(),
            ),
            (
                "luz:component_format",
                format_component(self.component_format),
            ),
        ];
        if let Some((ks, n)) = &self.parts {
            a.push(("luz:part", format_parts(ks, *n)));
        }
        a.into_iter().map(|(k, v)| (k.to_string(), v)).collect()
    }

    fn from_attributes(path: &Path, attrs: &[(String, String)]) -> Result<Self, String> {
        let name = path.display();
        let get = |k: &str| -> Result<&str, String> {
            attrs
                .iter()
                .find(|(a, _)| a == k)
                .map(|(_, v)| v.as_str())
                .ok_or_else(|| format!("'{name}': the part header has no {k}"))
        };
        match attrs.iter().find(|(a, _)| a == "luz:format") {
            Some((_, f)) if f == FORMAT => {}
            Some((_, f)) => {
                return Err(format!(
                    "'{name}' is a luz part of format '{f}'; this luz reads '{FORMAT}'"
                ));
            }
            None => {
                return Err(format!(
                    "'{name}' is not a luz part file (no luz:format in its header): parts are \
                     written by `luz render --part K/N` or `--samples A..B`, or `luz merge --raw`"
                ));
            }
        }
        let bad = |k: &str, v: &str| format!("'{name}': the part header's {k} '{v}' is malformed");
        let num = |k: &str| -> Result<u64, String> {
            let v = get(k)?;
            v.parse().map_err(|_| bad(k, v))
        };
        let (w, h) = {
            let v = get("luz:resolution")?;
            let (a, b) = v.split_once('x').ok_or_else(|| bad("luz:resolution", v))?;
            (
                a.parse().map_err(|_| bad("luz:resolution", v))?,
                b.parse().map_err(|_| bad("luz:resolution", v))?,
            )
        };
        let crop = {
            let v = get("luz:crop")?;
            let c: Vec<u32> = v
                .split(' ')
                .map(|x| x.parse().map_err(|_| bad("luz:crop", v)))
                .collect::<Result<_, _>>()?;
            <[u32; 4]>::try_from(c).map_err(|_| bad("luz:crop", v))?
        };
        // As `hdrfilm` allows: at most 32768 pixels per side, a non-empty crop inside the film
        // (so that a forged header cannot ask the merge for an absurd allocation).
        let side = 1u32 << 15;
        if !(1..=side).contains(&w) || !(1..=side).contains(&h) {
            return Err(format!(
                "'{name}': the part header's resolution {w}x{h} is not 1 to {side} pixels per side"
            ));
        }
        let inside = |o: u32, n: u32, full: u32| n > 0 && o as u64 + n as u64 <= full as u64;
        if !inside(crop[0], crop[2], w) || !inside(crop[1], crop[3], h) {
            return Err(format!(
                "'{name}': the part header's crop window {}x{} at ({}, {}) is not a non-empty \
                 window of the {w}x{h} film",
                crop[2], crop[3], crop[0], crop[1]
            ));
        }
        let total = match get("luz:spp_total")? {
            "unbounded" => None,
            v => Some(v.parse().map_err(|_| bad("luz:spp_total", v))?),
        };
        let parts = match attrs.iter().find(|(a, _)| a == "luz:part") {
            None => None,
            Some((_, v)) => Some(parse_parts(v).ok_or_else(|| bad("luz:part", v))?),
        };
        let samples = {
            let v = get("luz:samples")?;
            Ranges::parse(v).map_err(|e| format!("'{name}': luz:samples: {e}"))?
        };
        let boolean = |k: &str| -> Result<bool, String> {
            match get(k)? {
                "true" => Ok(true),
                "false" => Ok(false),
                v => Err(bad(k, v)),
            }
        };
        Ok(PartInfo {
            scene: get("luz:scene")?.to_string(),
            scene_hash: get("luz:scene_hash")?.to_string(),
            defines: get("luz:defines")?.to_string(),
            width: w,
            height: h,
            crop,
            filter: get("luz:filter")?.to_string(),
            sample_border: boolean("luz:sample_border")?,
            sampler: get("luz:sampler")?.to_string(),
            sample_count: num("luz:sample_count")? as u32,
            seed: num("luz:seed")?,
            total,
            parts,
            samples,
            version: get("luz:version")?.to_string(),
            seconds: {
                let v = get("luz:render_seconds")?;
                v.parse().map_err(|_| bad("luz:render_seconds", v))?
            },
            nonfinite: num("luz:nonfinite")?,
            interrupted: boolean("luz:interrupted")?,
            alpha: match get("luz:pixel_format")? {
                "rgba" => true,
                "rgb" => false,
                v => return Err(bad("luz:pixel_format", v)),
            },
            component_format: match get("luz:component_format")? {
                "float32" => ComponentFormat::Float32,
                "float16" => ComponentFormat::Float16,
                v => return Err(bad("luz:component_format", v)),
            },
        })
    }
}

fn total_str(t: Option<u32>) -> String {
    t.map_or("unbounded".into(), |t| t.to_string())
}

fn format_component(c: ComponentFormat) -> String {
    match c {
        ComponentFormat::Float16 => "float16",
        ComponentFormat::Float32 => "float32",
    }
    .into()
}

/// The `-D` defines in effect (the last of a name wins, as the loader reads them) as
/// `a="1", b="x"`, sorted by name.
pub fn format_defines(defines: &[(String, String)]) -> String {
    let effective: std::collections::BTreeMap<&str, &str> = defines
        .iter()
        .map(|(k, v)| (k.as_str(), v.as_str()))
        .collect();
    let mut s = String::new();
    for (i, (k, v)) in effective.into_iter().enumerate() {
        if i > 0 {
            s.push_str(", ");
        }
        let _ = write!(s, "{k}={v:?}");
    }
    s
}

/// `0/4`, or `0,2/4` for a merge of parts 0 and 2.
fn format_parts(ks: &[u32], n: u32) -> String {
    let ks: Vec<String> = ks.iter().map(|k| k.to_string()).collect();
    format!("{}/{n}", ks.join(","))
}

fn parse_parts(s: &str) -> Option<(Vec<u32>, u32)> {
    let (ks, n) = s.split_once('/')?;
    let n: u32 = n.parse().ok()?;
    let ks: Vec<u32> = ks
        .split(',')
        .map(|k| k.parse().ok().filter(|&k| k < n))
        .collect::<Option<_>>()?;
    Some((ks, n))
}

/// A part read from its file.
pub struct Part {
    pub path: PathBuf,
    pub info: PartInfo,
    /// The sums over the crop window.
    pub film: Accumulator,
}

const SUM: [&str; 4] = ["sum.R", "sum.G", "sum.B", "sum.A"];
const WEIGHT: &str = "weight";

/// Writes a part file (atomically): the film's sums as float32 channels and `info` (with
/// `info.samples`) as its header.
pub fn write_part(path: &Path, info: &PartInfo, film: &Accumulator) -> Result<(), String> {
    use exr::prelude::*;
    if let Some(i) = film
        .data
        .iter()
        .position(|p| p.iter().any(|&v| !(v as f32).is_finite()))
    {
        return Err(format!(
            "cannot write '{}': the sums of pixel ({}, {}) ({:?}) do not fit float32",
            path.display(),
            film.x0 + (i as u32 % film.width) as i32,
            film.y0 + (i as u32 / film.width) as i32,
            film.data[i]
        ));
    }
    let size = (film.width as usize, film.height as usize);
    let channel = |c: usize| -> Vec<f32> { film.data.iter().map(|p| p[c] as f32).collect() };
    let mut list = vec![AnyChannel::new(WEIGHT, FlatSamples::F32(channel(4)))];
    let n = if info.alpha { 4 } else { 3 };
    for (c, name) in SUM.iter().enumerate().take(n) {
        list.push(AnyChannel::new(*name, FlatSamples::F32(channel(c))));
    }
    let mut attrs = LayerAttributes::named("");
    attrs.layer_position = Vec2(film.x0, film.y0);
    for (k, v) in info.to_attributes() {
        attrs.other.insert(
            Text::from(k.as_str()),
            AttributeValue::Text(Text::from(v.as_str())),
        );
    }
    let layer = Layer::new(
        size,
        attrs,
        Encoding::FAST_LOSSLESS,
        AnyChannels::sort(SmallVec::from_vec(list)),
    );
    crate::image_io::write_atomically(path, |tmp| {
        Image::from_layer(layer)
            .write()
            .to_file(tmp)
            .map_err(|e| e.to_string())
    })
}

/// Reads the header of a part file.
pub fn read_part_info(path: &Path) -> Result<PartInfo, String> {
    let attrs = crate::image_io::read_exr_attributes(path)?;
    PartInfo::from_attributes(path, &attrs)
}

/// Reads a part file, checking that its channels match its header.
pub fn read_part(path: &Path) -> Result<Part, String> {
    let info = read_part_info(path)?;
    let mut film = Accumulator {
        x0: info.crop[0] as i32,
        y0: info.crop[1] as i32,
        width: info.crop[2],
        height: info.crop[3],
        data: vec![[0.0; 5]; info.crop[2] as usize * info.crop[3] as usize],
    };
    add_sums(path, &info, &mut film)?;
    Ok(Part {
        path: path.to_path_buf(),
        info,
        film,
    })
}

/// Adds the sums of the part file `path`, whose header is `info`, to `film`.
fn add_sums(path: &Path, info: &PartInfo, film: &mut Accumulator) -> Result<(), String> {
    use exr::prelude::*;
    let name = path.display();
    let img = read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .first_valid_layer()
        .all_attributes()
        .from_file(path)
        .map_err(|e| format!("cannot read '{name}': {e}"))?;
    let layer = &img.layer_data;
    let header: Vec<(String, String)> = layer
        .attributes
        .other
        .iter()
        .filter_map(|(k, v)| match v {
            AttributeValue::Text(t) => Some((k.to_string(), t.to_string())),
            _ => None,
        })
        .collect();
    if PartInfo::from_attributes(path, &header)? != *info {
        return Err(format!("'{name}' changed while it was being merged"));
    }
    let (w, h) = (layer.size.0, layer.size.1);
    if (w as u32, h as u32) != (info.crop[2], info.crop[3]) || w * h != film.data.len() {
        return Err(format!(
            "'{name}': the image is {w}x{h} but its header gives a {}x{} crop window",
            info.crop[2], info.crop[3]
        ));
    }
    let find = |n: &str| -> std::result::Result<&Vec<f32>, String> {
        let c = layer
            .channel_data
            .list
            .iter()
            .find(|c| c.name.to_string() == n)
            .ok_or_else(|| format!("'{name}': the part has no channel {n}"))?;
        match &c.sample_data {
            FlatSamples::F32(v) => Ok(v),
            _ => Err(format!("'{name}': channel {n} is not float32")),
        }
    };
    let n = if info.alpha { 4 } else { 3 };
    let mut cols = Vec::new();
    for s in SUM.iter().take(n) {
        cols.push(find(s)?);
    }
    let weight = find(WEIGHT)?;
    for (i, px) in film.data.iter_mut().enumerate() {
        for c in 0..n {
            px[c] += cols[c][i] as f64;
        }
        px[4] += weight[i] as f64;
    }
    Ok(())
}

/// The sum of parts.
pub struct Merged {
    /// The parts' common fields, with the union of their samples, the sum of their times and
    /// NaN counts; `parts` the union of their part numbers where they share one split.
    pub info: PartInfo,
    pub film: Accumulator,
    /// Sample indices of 0..total that no part holds (empty for a complete merge).
    pub missing: Ranges,
    /// Parts of a time-budget split that no file holds.
    pub missing_parts: Vec<u32>,
    /// How many files were merged.
    pub files: usize,
}

/// Sums the part files `paths`: refuses parts of different renders, parts holding the same
/// samples, and (unless `partial`) an incomplete set, with a message naming the files. The
/// headers are checked before any pixel is read, and one part's pixels are held at a time.
pub fn merge(paths: &[PathBuf], partial: bool) -> Result<Merged, String> {
    let infos: Vec<(PathBuf, PartInfo)> = paths
        .iter()
        .map(|p| Ok((p.clone(), read_part_info(p)?)))
        .collect::<Result<_, String>>()?;
    let (info, order, missing, missing_parts) = check(&infos, partial)?;
    let mut film = Accumulator {
        x0: info.crop[0] as i32,
        y0: info.crop[1] as i32,
        width: info.crop[2],
        height: info.crop[3],
        data: vec![[0.0; 5]; info.crop[2] as usize * info.crop[3] as usize],
    };
    // In the order of the parts' first samples: the same sums whatever the file order.
    for i in order {
        add_sums(&infos[i].0, &infos[i].1, &mut film)?;
    }
    Ok(Merged {
        info,
        film,
        missing,
        missing_parts,
        files: paths.len(),
    })
}

type Checked = (PartInfo, Vec<usize>, Ranges, Vec<u32>);

/// The merge's checks on the headers alone: the merged header, the order in which to add the
/// parts, the missing samples and the missing parts.
fn check(parts: &[(PathBuf, PartInfo)], partial: bool) -> Result<Checked, String> {
    let Some((first_path, first)) = parts.first() else {
        return Err("no parts to merge".into());
    };
    let name = |p: &Path| p.display().to_string();
    for (i, (p, _)) in parts.iter().enumerate() {
        if let Some((q, _)) = parts[..i].iter().find(|(q, _)| same_file(q, p)) {
            return Err(if q == p {
                format!("'{}' is given twice: each part may be merged once", name(p))
            } else {
                format!(
                    "'{}' and '{}' are the same file: each part may be merged once",
                    name(q),
                    name(p)
                )
            });
        }
    }
    let id = first.identity();
    for (p, info) in &parts[1..] {
        let diff: Vec<String> = id
            .iter()
            .zip(info.identity())
            .filter(|(a, b)| a.1 != b.1)
            .map(|(a, b)| {
                format!(
                    "{} {} in '{}', {} in '{}'",
                    a.0,
                    b.1,
                    name(p),
                    a.1,
                    name(first_path)
                )
            })
            .collect();
        if !diff.is_empty() {
            return Err(format!(
                "'{}' does not belong with '{}' (a part of another render): {}",
                name(p),
                name(first_path),
                diff.join("; ")
            ));
        }
    }
    for (i, (p, a)) in parts.iter().enumerate() {
        for (q, b) in &parts[..i] {
            let both = a.samples.intersection(&b.samples);
            if !both.is_empty() {
                let what = if a.samples == b.samples {
                    "hold the same samples (one part under two names?)"
                } else {
                    "overlap (parts of different splits?)"
                };
                return Err(format!(
                    "'{}' and '{}' {what}: both hold samples {both}; each sample may count once",
                    name(q),
                    name(p),
                ));
            }
        }
    }
    let mut order: Vec<usize> = (0..parts.len()).collect();
    order.sort_by_key(|&i| parts[i].1.samples.first());
    let mut info = first.clone();
    info.samples = Ranges::new();
    info.seconds = 0.0;
    info.nonfinite = 0;
    info.interrupted = false;
    for &i in &order {
        let p = &parts[i].1;
        for r in p.samples.ranges() {
            info.samples.add(r.clone());
        }
        info.seconds += p.seconds;
        info.nonfinite += p.nonfinite;
        info.interrupted |= p.interrupted;
    }
    // The split the files come from, when they share one.
    let split = parts
        .iter()
        .map(|(_, p)| p.parts.as_ref().map(|(_, n)| *n))
        .collect::<Option<Vec<u32>>>()
        .filter(|ns| ns.iter().all(|&n| n == ns[0]))
        .map(|ns| ns[0]);
    info.parts = split.map(|n| {
        let mut ks: Vec<u32> = parts
            .iter()
            .flat_map(|(_, p)| p.parts.iter().flat_map(|(ks, _)| ks.iter().copied()))
            .collect();
        ks.sort_unstable();
        (ks, n)
    });
    if info.total.is_none() && split.is_none() {
        let desc: Vec<String> = parts
            .iter()
            .map(|(p, i)| {
                let part = i.parts.as_ref().map_or("not a --part".into(), |(ks, n)| {
                    format!("part {}", format_parts(ks, *n))
                });
                format!("'{}' is {part}", name(p))
            })
            .collect();
        return Err(format!(
            "the parts of a time-budget render come from different splits ({}): merge the parts of one `--part K/N` split",
            desc.join(", ")
        ));
    }
    let missing = info
        .total
        .map_or_else(Ranges::new, |t| info.samples.missing(t));
    let missing_parts: Vec<u32> = match (&info.parts, info.total) {
        (Some((ks, n)), None) => (0..*n).filter(|k| !ks.contains(k)).collect(),
        _ => Vec::new(),
    };
    let complete = missing.is_empty() && missing_parts.is_empty();
    if !partial && !complete {
        let mut msg = String::new();
        if let Some(t) = info.total {
            let _ = write!(
                msg,
                "samples {missing} of {t} per pixel are missing ({} present",
                info.samples.count()
            );
            if let Some((_, n)) = &info.parts {
                let lacking: Vec<String> = (0..*n)
                    .filter(|&k| {
                        !missing
                            .intersection(&Ranges::of(part_range(k, *n, t)))
                            .is_empty()
                    })
                    .map(|k| format!("{k}/{n}"))
                    .collect();
                let _ = write!(msg, "; part {} of the split", lacking.join(", "));
            }
            msg.push(')');
        } else {
            let n = info.parts.as_ref().map_or(0, |p| p.1);
            let names: Vec<String> = missing_parts.iter().map(|k| format!("{k}/{n}")).collect();
            let _ = write!(
                msg,
                "part {} of the time-budget split {} missing",
                names.join(", "),
                if names.len() == 1 { "is" } else { "are" }
            );
        }
        msg.push_str(
            "; render them and merge again, or merge with --partial to write the image of the samples present",
        );
        return Err(msg);
    }
    Ok((info, order, missing, missing_parts))
}

fn same_file(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(x), Ok(y)) => x == y,
        _ => a == b,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::film::Rfilter;

    fn film_spec() -> FilmSpec {
        FilmSpec {
            width: 8,
            height: 6,
            crop_x: 2,
            crop_y: 1,
            crop_width: 3,
            crop_height: 2,
            filter: Rfilter::Gaussian { stddev: 0.5 },
            pixel_format: PixelFormat::Rgba,
            component_format: ComponentFormat::Float16,
            sample_border: false,
        }
    }

    fn info(samples: &str) -> PartInfo {
        let mut i = PartInfo::new(
            &film_spec(),
            "s.xml".into(),
            "abc".into(),
            &[("b".into(), "1".into()), ("a".into(), "x, y".into())],
            &crate::sensor::SamplerSpec::default(),
            5,
            Some(16),
            Some((1, 2)),
        );
        i.samples = Ranges::parse(samples).unwrap();
        i.seconds = 1.25;
        i
    }

    fn temp(name: &str) -> PathBuf {
        std::env::temp_dir().join(format!("luz-part-{}-{name}", std::process::id()))
    }

    #[test]
    fn a_part_file_round_trips_its_header_and_float32_sums() {
        let mut film = Accumulator::new(&film_spec());
        for (i, p) in film.data.iter_mut().enumerate() {
            *p = [0.1 * i as f64, 1.0 / 3.0, 2.5, 0.75, 4.0 + i as f64];
        }
        let path = temp("round-trip.exr");
        write_part(&path, &info("8..16"), &film).unwrap();
        let p = read_part(&path).unwrap();
        std::fs::remove_file(&path).unwrap();
        assert_eq!(p.info, info("8..16"));
        assert_eq!(p.info.defines, r#"a="x, y", b="1""#);
        assert_eq!((p.film.x0, p.film.y0, p.film.width), (2, 1, 3));
        for (a, b) in p.film.data.iter().zip(&film.data) {
            for c in 0..5 {
                assert_eq!(a[c], b[c] as f32 as f64);
            }
        }
    }

    #[test]
    fn forged_resolutions_and_crop_windows_are_refused() {
        let path = Path::new("forged.exr");
        let with = |key: &str, value: &str| {
            let mut a = info("0..8").to_attributes();
            a.iter_mut().find(|(k, _)| k == key).unwrap().1 = value.into();
            PartInfo::from_attributes(path, &a)
        };
        assert_eq!(with("luz:seed", "5"), Ok(info("0..8")));
        for (key, value, needle) in [
            ("luz:resolution", "4294967295x4294967295", "1 to 32768"),
            ("luz:resolution", "0x6", "1 to 32768"),
            ("luz:crop", "0 0 100000 1", "crop window"),
            ("luz:crop", "4294967295 0 2 2", "crop window"),
            ("luz:crop", "0 0 0 2", "crop window"),
        ] {
            let e = with(key, value).unwrap_err();
            assert!(
                e.contains("forged.exr") && e.contains(needle),
                "{value}: {e}"
            );
        }
    }

    #[test]
    fn sums_beyond_float32_are_an_error_not_infinity() {
        let mut film = Accumulator::new(&film_spec());
        film.data[4][0] = 1e39;
        let path = temp("overflow.exr");
        let e = write_part(&path, &info("0..4"), &film).unwrap_err();
        assert!(e.contains("pixel (3, 2)") && e.contains("float32"), "{e}");
        assert!(!path.exists());
    }

    #[test]
    fn the_headers_decide_what_merges() {
        let a = (PathBuf::from("a.exr"), info("0..8"));
        let b = (PathBuf::from("b.exr"), info("8..16"));
        let (merged, order, missing, _) = check(&[b.clone(), a.clone()], false).unwrap();
        assert_eq!(order, vec![1, 0], "summed in the order of the first sample");
        assert_eq!(merged.samples.to_string(), "0..16");
        assert_eq!(merged.seconds, 2.5);
        assert!(missing.is_empty());
        let e = check(std::slice::from_ref(&a), false).unwrap_err();
        assert!(
            e.contains("samples 8..16 of 16") && e.contains("part 1/2"),
            "{e}"
        );
        let mut c = b.clone();
        c.1.filter = format!("{:?}", Rfilter::Box { radius: 0.5 });
        let e = check(&[a.clone(), c], false).unwrap_err();
        assert!(e.contains("'b.exr' does not belong with 'a.exr'") && e.contains("filter"));
        let mut d = b.clone();
        d.1.samples = Ranges::parse("4..16").unwrap();
        let e = check(&[a, d], false).unwrap_err();
        assert!(e.contains("overlap") && e.contains("4..8"), "{e}");
    }
}
