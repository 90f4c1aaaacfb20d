//! Named indices of refraction, as Mitsuba 3 knows them (`ior.h`: Hecht, *Optics*, 4th ed.;
//! measured between 0 and 20 °C at about 589 nm), and [`read_ior`], which reads an IOR parameter
//! given either as a number or as one of these names.
//!
//! | name                   | IOR      |
//! |------------------------|----------|
//! | `vacuum`               | 1.0      |
//! | `helium`               | 1.000036 |
//! | `hydrogen`             | 1.000132 |
//! | `air`                  | 1.000277 |
//! | `carbon dioxide`       | 1.00045  |
//! | `water`                | 1.3330   |
//! | `acetone`              | 1.36     |
//! | `ethanol`              | 1.361    |
//! | `carbon tetrachloride` | 1.461    |
//! | `glycerol`             | 1.4729   |
//! | `benzene`              | 1.501    |
//! | `silicone oil`         | 1.52045  |
//! | `bromine`              | 1.661    |
//! | `water ice`            | 1.31     |
//! | `fused quartz`         | 1.458    |
//! | `pyrex`                | 1.470    |
//! | `acrylic glass`        | 1.49     |
//! | `polypropylene`        | 1.49     |
//! | `bk7`                  | 1.5046   |
//! | `sodium chloride`      | 1.544    |
//! | `amber`                | 1.55     |
//! | `pet`                  | 1.5750   |
//! | `diamond`              | 2.419    |
//!
//! Names are matched case-insensitively, as in Mitsuba.
//!
//! ```xml
//! <string name="int_ior" value="water"/>   <!-- or -->   <float name="int_ior" value="1.333"/>
//! ```

use luz_core::props::{Props, Result};

/// Mitsuba 3.9.1's presets, in its order.
pub const PRESETS: &[(&str, f32)] = &[
    ("vacuum", 1.0),
    ("helium", 1.000036),
    ("hydrogen", 1.000132),
    ("air", 1.000277),
    ("carbon dioxide", 1.00045),
    ("water", 1.3330),
    ("acetone", 1.36),
    ("ethanol", 1.361),
    ("carbon tetrachloride", 1.461),
    ("glycerol", 1.4729),
    ("benzene", 1.501),
    ("silicone oil", 1.52045),
    ("bromine", 1.661),
    ("water ice", 1.31),
    ("fused quartz", 1.458),
    ("pyrex", 1.470),
    ("acrylic glass", 1.49),
    ("polypropylene", 1.49),
    ("bk7", 1.5046),
    ("sodium chloride", 1.544),
    ("amber", 1.55),
    ("pet", 1.5750),
    ("diamond", 2.419),
];

/// The IOR of a named material (case-insensitive), or `None`.
pub fn lookup(name: &str) -> Option<f32> {
    let lower = name.to_lowercase();
    PRESETS.iter().find(|(n, _)| *n == lower).map(|&(_, v)| v)
}

/// The preset names, comma separated, for messages.
pub fn preset_names() -> String {
    PRESETS
        .iter()
        .map(|(n, _)| *n)
        .collect::<Vec<_>>()
        .join(", ")
}

/// Reads the IOR parameter `name`: a `<float>` (or `<integer>`) is taken as it is, a `<string>`
/// names a preset; absent, the preset `default_name` is used. The value must be positive and
/// finite; an unknown name is an error listing the presets.
pub fn read_ior(props: &mut Props, name: &str, default_name: &str) -> Result<f32> {
    let value = match props.float_opt(name) {
        Ok(Some(v)) => v,
        Ok(None) => {
            lookup(default_name).unwrap_or_else(|| panic!("'{default_name}' is not an IOR preset"))
        }
        Err(float_err) => match props.string_opt(name) {
            Ok(Some(s)) => lookup(&s).ok_or_else(|| {
                props.error(
                    name,
                    format!(
                        "unknown IOR name '{s}'; give a number or one of: {}",
                        preset_names()
                    ),
                )
            })?,
            // Neither a number nor a string (or a non-finite number): report the float error.
            _ => return Err(float_err),
        },
    };
    if !(value > 0.0 && value.is_finite()) {
        return Err(props.error(
            name,
            format!("an index of refraction must be positive, got {value}"),
        ));
    }
    Ok(value)
}

#[cfg(test)]
mod tests {
    use super::*;
    use luz_core::props::{SrcPos, Value};
    use std::path::Path;

    fn props_with(v: Option<Value>) -> Props {
        let pos = SrcPos {
            file: "t.xml".into(),
            line: 1,
            col: 1,
        };
        let mut p = Props::new("bsdf", "dielectric", pos.clone(), Path::new("."));
        if let Some(v) = v {
            p.insert("int_ior", v, pos).unwrap();
        }
        p
    }

    #[test]
    fn presets_are_unique_and_physical() {
        for (i, (n, v)) in PRESETS.iter().enumerate() {
            assert!(*v >= 1.0 && *v < 3.0, "{n}");
            assert!(PRESETS[i + 1..].iter().all(|(m, _)| m != n), "{n} twice");
        }
        assert_eq!(PRESETS.len(), 23);
    }

    #[test]
    fn numbers_names_and_defaults() {
        let mut p = props_with(Some(Value::Float(1.7)));
        assert_eq!(read_ior(&mut p, "int_ior", "bk7").unwrap(), 1.7);
        p.finish().unwrap();
        let mut p = props_with(Some(Value::Str("Water".into())));
        assert_eq!(read_ior(&mut p, "int_ior", "bk7").unwrap(), 1.333);
        p.finish().unwrap();
        let mut p = props_with(Some(Value::Str("water ice".into())));
        assert_eq!(read_ior(&mut p, "int_ior", "bk7").unwrap(), 1.31);
        let mut p = props_with(None);
        assert_eq!(read_ior(&mut p, "int_ior", "bk7").unwrap(), 1.5046);
        assert_eq!(read_ior(&mut p, "ext_ior", "air").unwrap(), 1.000277);
    }

    #[test]
    fn bad_values_are_errors() {
        let mut p = props_with(Some(Value::Str("glass".into())));
        let e = read_ior(&mut p, "int_ior", "bk7").unwrap_err().to_string();
        assert!(
            e.contains("'glass'") && e.contains("diamond") && e.contains("t.xml:1:1"),
            "{e}"
        );
        let mut p = props_with(Some(Value::Float(-1.5)));
        assert!(read_ior(&mut p, "int_ior", "bk7").is_err());
        let mut p = props_with(Some(Value::Float(0.0)));
        assert!(read_ior(&mut p, "int_ior", "bk7").is_err());
        let mut p = props_with(Some(Value::Bool(true)));
        let e = read_ior(&mut p, "int_ior", "bk7").unwrap_err().to_string();
        assert!(e.contains("expected a float"), "{e}");
    }
}
