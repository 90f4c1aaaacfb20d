//! Attribute values: `$name` substitution, attribute checks, numbers and the property elements
//! (`<float>`, `<rgb>`, `<spectrum>` …). `<transform>` is in [`crate::transform`].

use crate::Loader;
use crate::files::{list_dirs, resolve};
use crate::limits::{MAX_SUBSTITUTED_BYTES, MAX_VALUE_BYTES, shorten};
use crate::spectrum::{SpectrumKind, pairs_to_rgb, uniform_to_rgb};
use crate::xml::Node;
use luz_core::props::{MAX_SPD_BYTES, Result, Value, read_input_file, show_bytes, to_f32};
use std::path::Path;

impl Loader<'_, '_> {
    /// An attribute with `$name` substitution applied.
    pub(crate) fn attr(&mut self, n: Node, name: &str) -> Result<Option<String>> {
        let Some(raw) = n.attribute(name) else {
            return Ok(None);
        };
        self.substitute(n, raw).map(Some)
    }

    pub(crate) fn required(&mut self, n: Node, name: &str) -> Result<String> {
        match self.attr(n, name)? {
            Some(v) => Ok(v),
            None => Err(self.err(
                n,
                format!("<{}> needs the attribute '{name}'", n.tag_name().name()),
            )),
        }
    }

    pub(crate) fn substitute(&mut self, n: Node, raw: &str) -> Result<String> {
        if !raw.contains('$') {
            return Ok(raw.to_string());
        }
        let mut out = String::with_capacity(raw.len());
        let mut rest = raw;
        while let Some(i) = rest.find('$') {
            out.push_str(&rest[..i]);
            let after = &rest[i + 1..];
            let len = after
                .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
                .unwrap_or(after.len());
            let name = &after[..len];
            if name.is_empty() {
                return Err(self.err(
                    n,
                    format!("'$' not followed by a parameter name in '{}'", shorten(raw)),
                ));
            }
            let value = if let Some(k) = self.st.defines.iter().rposition(|(k, _)| k == name) {
                // The last -D of a name wins; the earlier ones are used up too.
                for (used, (d, _)) in self.st.used_defines.iter_mut().zip(self.st.defines) {
                    *used |= d == name;
                }
                self.st.defines[k].1.clone()
            } else if let Some(v) = self.st.defaults.get(name) {
                v.clone()
            } else {
                return Err(self.err(
                    n,
                    format!("'${name}' is not defined: add <default name=\"{name}\" value=\"…\"/> or pass -D {name}=…"),
                ));
            };
            out.push_str(&value);
            rest = &after[len..];
            self.check_expansion(n, raw, out.len() + rest.len())?;
        }
        out.push_str(rest);
        self.st.substituted += out.len();
        if self.st.substituted > MAX_SUBSTITUTED_BYTES {
            return Err(self.err(
                n,
                format!(
                    "'$' substitution has produced {} in this load; luz allows at most {} in all",
                    show_bytes(self.st.substituted as u64),
                    show_bytes(MAX_SUBSTITUTED_BYTES as u64)
                ),
            ));
        }
        Ok(out)
    }

    /// Refuses a value whose substitution grows beyond [`MAX_VALUE_BYTES`] (checked as it
    /// grows, before the bytes are allocated).
    fn check_expansion(&self, n: Node, raw: &str, len: usize) -> Result<()> {
        if len > MAX_VALUE_BYTES {
            return Err(self.err(
                n,
                format!(
                    "'{}' expands to more than {} by '$' substitution; luz allows values of at most {}",
                    shorten(raw),
                    show_bytes(len as u64),
                    show_bytes(MAX_VALUE_BYTES as u64)
                ),
            ));
        }
        Ok(())
    }

    /// Rejects attributes other than `allowed`.
    pub(crate) fn check_attrs(&self, n: Node, allowed: &[&str]) -> Result<()> {
        for a in n.attributes() {
            if !allowed.contains(&a.name()) {
                return Err(self.err(
                    n,
                    format!(
                        "<{}> does not take the attribute '{}'; it takes: {}",
                        n.tag_name().name(),
                        a.name(),
                        allowed.join(", ")
                    ),
                ));
            }
        }
        Ok(())
    }

    pub(crate) fn numbers(&self, n: Node, s: &str, what: &str) -> Result<Vec<f64>> {
        s.split(|c: char| c == ',' || c.is_whitespace())
            .filter(|t| !t.is_empty())
            .map(|t| {
                t.parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| {
                        self.err(
                            n,
                            format!("{what}: '{}' is not a finite number", shorten(t)),
                        )
                    })
            })
            .collect()
    }

    pub(crate) fn number(&mut self, n: Node, attr: &str) -> Result<f64> {
        let s = self.required(n, attr)?;
        let what = describe(n, attr, &s);
        let v = self.numbers(n, &s, &what)?;
        if v.len() != 1 {
            return Err(self.err(n, format!("{what}: expected one number")));
        }
        Ok(v[0])
    }

    /// x/y/z attributes (each defaulting to `default`) or a `value="x, y, z"`.
    pub(crate) fn xyz(&mut self, n: Node, default: f64, allow_scalar: bool) -> Result<[f64; 3]> {
        if let Some(v) = self.attr(n, "value")? {
            if ["x", "y", "z"].iter().any(|a| n.attribute(*a).is_some()) {
                return Err(self.err(n, "give either 'value' or x/y/z, not both"));
            }
            let what = describe(n, "value", &v);
            let v = self.numbers(n, &v, &what)?;
            return match v.len() {
                3 => Ok([v[0], v[1], v[2]]),
                1 if allow_scalar => Ok([v[0]; 3]),
                k => Err(self.err(n, format!("{what}: expected 3 numbers, found {k}"))),
            };
        }
        let mut out = [default; 3];
        for (i, a) in ["x", "y", "z"].iter().enumerate() {
            if n.attribute(*a).is_some() {
                out[i] = self.number(n, a)?;
            }
        }
        Ok(out)
    }

    /// `v` as the f32s luz computes with: a value that overflows float32 is an error.
    fn floats32(&self, n: Node, what: &str, v: &[f64]) -> Result<Vec<f32>> {
        v.iter()
            .map(|&x| to_f32(x).map_err(|m| self.err(n, format!("{what}: {m}"))))
            .collect()
    }

    /// A property element of an element with tag `parent`.
    pub(crate) fn property(&mut self, n: Node, parent: &str) -> Result<Value> {
        let tag = n.tag_name().name();
        let what = |s: &str| {
            format!(
                "<{tag} name=\"{}\" value=\"{}\">",
                shorten(n.attribute("name").unwrap_or("")),
                shorten(s)
            )
        };
        match tag {
            "float" => {
                self.check_attrs(n, &["name", "value"])?;
                Ok(Value::Float(self.number(n, "value")?))
            }
            "integer" => {
                self.check_attrs(n, &["name", "value"])?;
                let s = self.required(n, "value")?;
                s.trim().parse::<i64>().map(Value::Int).map_err(|_| {
                    self.err(
                        n,
                        format!("{}: '{}' is not an integer", what(&s), shorten(&s)),
                    )
                })
            }
            "boolean" => {
                self.check_attrs(n, &["name", "value"])?;
                let s = self.required(n, "value")?;
                match s.trim().to_ascii_lowercase().as_str() {
                    "true" => Ok(Value::Bool(true)),
                    "false" => Ok(Value::Bool(false)),
                    _ => Err(self.err(n, format!("{}: expected true or false", what(&s)))),
                }
            }
            "string" => {
                self.check_attrs(n, &["name", "value"])?;
                Ok(Value::Str(self.required(n, "value")?))
            }
            "rgb" => {
                self.check_attrs(n, &["name", "value"])?;
                let s = self.required(n, "value")?;
                let v = self.numbers(n, &s, &what(&s))?;
                let v = self.floats32(n, &what(&s), &v)?;
                match v.len() {
                    1 => Ok(Value::Rgb(glam::Vec3::splat(v[0]))),
                    3 => Ok(Value::Rgb(glam::Vec3::new(v[0], v[1], v[2]))),
                    k => Err(self.err(
                        n,
                        format!("{}: expected 1 or 3 numbers, found {k}", what(&s)),
                    )),
                }
            }
            "spectrum" => self.spectrum(n, parent),
            "point" | "vector" => {
                self.check_attrs(n, &["name", "value", "x", "y", "z"])?;
                let xyz = self.xyz(n, 0.0, false)?;
                let xyz = self.world_point(n, xyz);
                let what = format!(
                    "<{tag} name=\"{}\">",
                    shorten(n.attribute("name").unwrap_or(""))
                );
                let [x, y, z] = self.floats32(n, &what, &xyz)?[..] else {
                    unreachable!("xyz gives three numbers")
                };
                let v = glam::Vec3::new(x, y, z);
                Ok(if tag == "point" {
                    Value::Point(v)
                } else {
                    Value::Vector(v)
                })
            }
            "transform" => self.transform_property(n),
            _ => unreachable!("property tags are listed"),
        }
    }

    /// `<spectrum name value>` (one value, or wavelength:value pairs in nm) or `<spectrum name
    /// filename="….spd">`, as the RGB colour Mitsuba's `*_rgb` variants use (see
    /// [`spectrum`]).
    pub(crate) fn spectrum(&mut self, n: Node, parent: &str) -> Result<Value> {
        self.check_attrs(n, &["name", "value", "filename"])?;
        let name = self.required(n, "name")?;
        let kind = SpectrumKind::of(parent, &name);
        let value = self.attr(n, "value")?;
        let file = self.attr(n, "filename")?;
        let (wavelengths, values) = match (value, file) {
            (Some(v), None) => {
                let what = describe(n, "value", &v);
                let tokens: Vec<&str> = v
                    .split(|c: char| c == ',' || c.is_whitespace())
                    .filter(|t| !t.is_empty())
                    .collect();
                if tokens.len() == 1 && !tokens[0].contains(':') {
                    let x = self.numbers(n, tokens[0], &what)?[0];
                    let rgb = uniform_to_rgb(x, kind);
                    if !rgb.is_finite() {
                        let m = to_f32(x)
                            .err()
                            .unwrap_or_else(|| "overflows float32".into());
                        return Err(self.err(n, format!("{what}: {m}")));
                    }
                    return Ok(Value::Rgb(rgb));
                }
                let mut pairs = Vec::with_capacity(tokens.len());
                for t in tokens {
                    let pair = t.split_once(':').and_then(|(w, x)| {
                        let w = w.parse::<f64>().ok().filter(|w| w.is_finite())?;
                        let x = x.parse::<f64>().ok().filter(|x| x.is_finite())?;
                        Some((w, x))
                    });
                    match pair {
                        Some(p) => pairs.push(p),
                        None => {
                            return Err(self.err(
                                n,
                                format!(
                                    "{what}: '{t}' is not a wavelength:value pair of finite numbers (give one value, or pairs like \"400:0.1, 700:0.5\")"
                                ),
                            ));
                        }
                    }
                }
                let what = what.clone();
                self.check_spectrum(n, &what, pairs)?
            }
            (None, Some(f)) => {
                let what = describe(n, "filename", &f);
                let Some(path) = resolve(&f, &self.st.resolver) else {
                    return Err(self.err(
                        n,
                        format!(
                            "{what}: file not found (looked in {})",
                            list_dirs(&self.st.resolver)
                        ),
                    ));
                };
                let pairs = self.spd_file(n, &what, &path)?;
                self.check_spectrum(n, &what, pairs)?
            }
            _ => {
                return Err(self.err(
                    n,
                    "<spectrum> needs either a 'value' or a 'filename' attribute (not both)",
                ));
            }
        };
        let (rgb, unclipped) = pairs_to_rgb(&wavelengths, &values, kind);
        if !rgb.is_finite() {
            return Err(self.err(
                n,
                format!(
                    "<spectrum name=\"{}\">: its colour {rgb} is not finite: it overflows float32 (luz computes in single precision; the largest magnitude is {:e})",
                    shorten(&name),
                    f32::MAX
                ),
            ));
        }
        if let Some(u) = unclipped {
            self.st.warnings.push(format!(
                "{}: <spectrum name=\"{name}\">: the colour {u} is outside {}; clipped to {rgb} (as Mitsuba does)",
                self.pos(n),
                if kind == SpectrumKind::Reflectance { "[0, 1]" } else { "the non-negative range" }
            ));
        }
        Ok(Value::Rgb(rgb))
    }

    /// At least two entries with strictly increasing wavelengths, as (wavelengths, values).
    pub(crate) fn check_spectrum(
        &self,
        n: Node,
        what: &str,
        pairs: Vec<(f64, f64)>,
    ) -> Result<(Vec<f64>, Vec<f64>)> {
        if pairs.len() < 2 {
            return Err(self.err(
                n,
                format!("{what}: a spectrum needs at least two wavelength:value pairs"),
            ));
        }
        if let Some(w) = pairs.windows(2).find(|w| w[1].0 <= w[0].0) {
            return Err(self.err(
                n,
                format!(
                    "{what}: wavelengths must increase ({} nm follows {} nm)",
                    w[1].0, w[0].0
                ),
            ));
        }
        Ok(pairs.into_iter().unzip())
    }

    /// A `.spd` file: a "wavelength value" pair per line, `#` starts a comment.
    pub(crate) fn spd_file(&mut self, n: Node, what: &str, path: &Path) -> Result<Vec<(f64, f64)>> {
        let is_spd = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("spd"));
        if !is_spd {
            return Err(self.err(
                n,
                format!("{what}: spectrum files must be '.spd' text files"),
            ));
        }
        let bytes = read_input_file(path, "spectrum file", MAX_SPD_BYTES)
            .map_err(|m| self.err(n, format!("{what}: {m}")))?;
        self.st.read_file(path);
        let text = String::from_utf8_lossy(&bytes);
        let mut pairs = Vec::new();
        for (i, line) in text.lines().enumerate() {
            let line = line.split('#').next().unwrap_or("");
            let nums: Vec<&str> = line.split_whitespace().collect();
            if nums.is_empty() {
                continue;
            }
            let parsed: Option<Vec<f64>> = nums
                .iter()
                .map(|t| t.parse::<f64>().ok().filter(|v| v.is_finite()))
                .collect();
            match parsed.as_deref() {
                Some([w, v]) => pairs.push((*w, *v)),
                _ => {
                    return Err(self.err(
                        n,
                        format!(
                            "{what}: {}:{}: expected 'wavelength value' (two finite numbers), found '{}'",
                            path.display(),
                            i + 1,
                            line.trim()
                        ),
                    ));
                }
            }
        }
        Ok(pairs)
    }
}

/// `<float name="radius" value="…">` or `<translate x="…">`: an attribute for messages.
pub(crate) fn describe(n: Node, attr: &str, value: &str) -> String {
    let tag = n.tag_name().name();
    let value = shorten(value);
    match n.attribute("name") {
        Some(name) => format!("<{tag} name=\"{}\" {attr}=\"{value}\">", shorten(name)),
        None => format!("<{tag} {attr}=\"{value}\">"),
    }
}
