//! Every BSDF case tabulated from Mitsuba 3.9.1 by `validation/bsdf_tables.py` (see its docstring
//! for the format of `validation/data/bsdf-cases.tsv` and `bsdf-tables.csv`), rebuilt in luz from
//! the same XML through `luz_bsdfs::create` and compared row by row:
//! - `eval` rows: f (without the cosine) and the pdf, to a relative 1e-3 with an absolute floor
//!   of 1e-5 (both renderers compute in f32);
//! - `sample` rows (deterministic outcomes: delta lobes, or no sample): the sampled direction to
//!   1e-5, the weight and the pdf to a relative 1e-3.
//!
//! Adding a model to the Python script's case list is enough for it to be checked here.

use glam::{Vec2, Vec3};
use luz_core::bsdf::{Bsdf, BsdfContext, ShadingPoint};
use luz_core::props::{Object, ObjectValue, Props, SrcPos, Value};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

fn data_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../validation/data")
}

/// A parsed XML element: tag, attributes, children. Enough XML for one-line BSDF snippets
/// (elements, attributes in double quotes, comments); no text content, entities or CDATA.
struct Element {
    tag: String,
    attrs: BTreeMap<String, String>,
    children: Vec<Element>,
}

impl Element {
    fn attr(&self, k: &str) -> &str {
        self.attrs
            .get(k)
            .unwrap_or_else(|| panic!("<{}> lacks the attribute '{k}'", self.tag))
    }
}

struct Parser<'a> {
    s: &'a str,
    at: usize,
}

impl<'a> Parser<'a> {
    fn rest(&self) -> &'a str {
        &self.s[self.at..]
    }
    fn skip_space_and_comments(&mut self) {
        loop {
            let r = self.rest();
            let trimmed = r.trim_start();
            self.at += r.len() - trimmed.len();
            if trimmed.starts_with("<!--") {
                let end = trimmed.find("-->").expect("unterminated comment");
                self.at += end + 3;
            } else {
                return;
            }
        }
    }
    fn eat(&mut self, token: &str) {
        assert!(
            self.rest().starts_with(token),
            "expected '{token}' at '{}'",
            self.rest()
        );
        self.at += token.len();
    }
    fn name(&mut self) -> String {
        let r = self.rest();
        let n = r
            .find(|c: char| !(c.is_alphanumeric() || c == '_' || c == '-' || c == ':'))
            .unwrap_or(r.len());
        assert!(n > 0, "expected a name at '{r}'");
        self.at += n;
        r[..n].to_string()
    }
    fn element(&mut self) -> Element {
        self.skip_space_and_comments();
        self.eat("<");
        let tag = self.name();
        let mut attrs = BTreeMap::new();
        loop {
            self.skip_space_and_comments();
            if self.rest().starts_with("/>") {
                self.eat("/>");
                return Element {
                    tag,
                    attrs,
                    children: vec![],
                };
            }
            if self.rest().starts_with('>') {
                self.eat(">");
                break;
            }
            let k = self.name();
            self.skip_space_and_comments();
            self.eat("=");
            self.skip_space_and_comments();
            self.eat("\"");
            let end = self.rest().find('"').expect("unterminated attribute");
            attrs.insert(k, self.rest()[..end].to_string());
            self.at += end + 1;
        }
        let mut children = Vec::new();
        loop {
            self.skip_space_and_comments();
            if self.rest().starts_with("</") {
                self.eat("</");
                let close = self.name();
                assert_eq!(close, tag, "mismatched closing tag");
                self.skip_space_and_comments();
                self.eat(">");
                return Element {
                    tag,
                    attrs,
                    children,
                };
            }
            children.push(self.element());
        }
    }
}

fn parse_xml(s: &str) -> Element {
    let mut p = Parser { s, at: 0 };
    let e = p.element();
    p.skip_space_and_comments();
    assert!(p.rest().is_empty(), "trailing text: '{}'", p.rest());
    e
}

fn floats(s: &str) -> Vec<f64> {
    s.split(|c: char| c == ',' || c.is_whitespace())
        .filter(|t| !t.is_empty())
        .map(|t| t.parse().unwrap_or_else(|_| panic!("bad number '{t}'")))
        .collect()
}

/// Builds a `<bsdf>` element through the luz registry, filling `Props` as the scene loader does.
fn build(e: &Element, case: &str) -> Arc<dyn Bsdf> {
    assert_eq!(e.tag, "bsdf");
    let pos = SrcPos {
        file: format!("bsdf-cases.tsv ({case})").into(),
        line: 1,
        col: 1,
    };
    let mut props = Props::new("bsdf", e.attr("type"), pos.clone(), &data_dir());
    for c in &e.children {
        if c.tag == "bsdf" {
            let child = build(c, case);
            let obj = Object {
                tag: "bsdf".into(),
                plugin: c.attr("type").into(),
                pos: pos.clone(),
                value: ObjectValue::Bsdf(child),
            };
            props
                .insert_object(c.attrs.get("name").map(|s| s.as_str()), obj)
                .unwrap();
            continue;
        }
        let v = c.attr("value");
        let value = match c.tag.as_str() {
            "float" => Value::Float(v.parse().unwrap()),
            "integer" => Value::Int(v.parse().unwrap()),
            "boolean" => Value::Bool(v == "true"),
            "string" => Value::Str(v.into()),
            "spectrum" => Value::Float(v.parse().unwrap()),
            "rgb" => {
                let f = floats(v);
                match f.len() {
                    1 => Value::Rgb(Vec3::splat(f[0] as f32)),
                    3 => Value::Rgb(Vec3::new(f[0] as f32, f[1] as f32, f[2] as f32)),
                    n => panic!("{case}: rgb with {n} values"),
                }
            }
            t => panic!("{case}: <{t}> is not supported by this test's reader"),
        };
        props.insert(c.attr("name"), value, pos.clone()).unwrap();
    }
    let b = luz_bsdfs::create(&mut props).unwrap_or_else(|err| panic!("{case}: {err}"));
    props.finish().unwrap_or_else(|err| panic!("{case}: {err}"));
    b
}

fn close(a: f32, b: f32, rel: f32, abs: f32) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs()) + abs
}

struct Row {
    case: String,
    kind: String,
    wi: Vec3,
    wo: Vec3,
    f: Vec3,
    pdf: f32,
    u1: f32,
    u2: Vec2,
}

fn read_rows() -> Vec<Row> {
    let text = std::fs::read_to_string(data_dir().join("bsdf-tables.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .unwrap_or_else(|| panic!("no column {name}"))
    };
    let idx: Vec<usize> = [
        "wi_x", "wi_y", "wi_z", "wo_x", "wo_y", "wo_z", "f_r", "f_g", "f_b", "pdf", "u1", "u2_x",
        "u2_y",
    ]
    .iter()
    .map(|n| col(n))
    .collect();
    let (case_col, kind_col) = (col("case"), col("kind"));
    lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let t: Vec<&str> = l.split(',').collect();
            let n: Vec<f32> = idx
                .iter()
                .map(|&i| {
                    t[i].parse()
                        .unwrap_or_else(|_| panic!("bad number in '{l}'"))
                })
                .collect();
            Row {
                case: t[case_col].into(),
                kind: t[kind_col].into(),
                wi: Vec3::new(n[0], n[1], n[2]),
                wo: Vec3::new(n[3], n[4], n[5]),
                f: Vec3::new(n[6], n[7], n[8]),
                pdf: n[9],
                u1: n[10],
                u2: Vec2::new(n[11], n[12]),
            }
        })
        .collect()
}

#[test]
fn luz_matches_mitsuba_tables() {
    let cases_text = std::fs::read_to_string(data_dir().join("bsdf-cases.tsv")).unwrap();
    let mut bsdfs = BTreeMap::new();
    for line in cases_text.lines().filter(|l| !l.trim().is_empty()) {
        let (id, xml) = line.split_once('\t').expect("id<TAB>xml");
        bsdfs.insert(id.to_string(), build(&parse_xml(xml), id));
    }
    let rows = read_rows();
    let ctx = BsdfContext::default();
    let sp = ShadingPoint {
        uv: Vec2::splat(0.5),
    };
    let (rel, abs) = (1e-3, 1e-5);
    let mut failures = Vec::new();
    // Per case: rows, largest relative difference of f (or of the sample weight), of the pdf.
    let mut per_case: BTreeMap<&str, (usize, f32, f32)> = BTreeMap::new();
    let rel_diff = |a: f32, b: f32| (a - b).abs() / (a.abs().max(b.abs()) + abs / rel);
    for r in &rows {
        let b = bsdfs
            .get(&r.case)
            .unwrap_or_else(|| panic!("row of unknown case {}", r.case));
        let entry = per_case.entry(&r.case).or_insert((0, 0.0, 0.0));
        entry.0 += 1;
        match r.kind.as_str() {
            "eval" => {
                let f = b.eval(&ctx, &sp, r.wi, r.wo);
                let pdf = b.pdf(&ctx, &sp, r.wi, r.wo);
                for c in 0..3 {
                    entry.1 = entry.1.max(rel_diff(f[c], r.f[c]));
                }
                entry.2 = entry.2.max(rel_diff(pdf, r.pdf));
                let ok =
                    (0..3).all(|c| close(f[c], r.f[c], rel, abs)) && close(pdf, r.pdf, rel, abs);
                if !ok {
                    failures.push(format!(
                        "{} eval wi={} wo={}: luz f={f} pdf={pdf}, mitsuba f={} pdf={}",
                        r.case, r.wi, r.wo, r.f, r.pdf
                    ));
                }
            }
            "sample" => {
                let s = b.sample(&ctx, &sp, r.wi, r.u1, r.u2);
                if let Some(s) = s {
                    for c in 0..3 {
                        entry.1 = entry.1.max(rel_diff(s.weight[c], r.f[c]));
                    }
                    entry.2 = entry.2.max(rel_diff(s.pdf, r.pdf));
                }
                let ok = match s {
                    None => r.pdf == 0.0,
                    Some(s) if r.pdf == 0.0 => s.weight == Vec3::ZERO,
                    Some(s) => {
                        s.lobe.is_delta()
                            && (s.wo - r.wo).abs().max_element() <= 1e-5
                            && (0..3).all(|c| close(s.weight[c], r.f[c], rel, abs))
                            && close(s.pdf, r.pdf, rel, abs)
                    }
                };
                if !ok {
                    failures.push(format!(
                        "{} sample wi={} u=({}, {}): luz {:?}, mitsuba wo={} weight={} pdf={}",
                        r.case,
                        r.wi,
                        r.u1,
                        r.u2,
                        s.map(|s| (s.wo, s.weight, s.pdf)),
                        r.wo,
                        r.f,
                        r.pdf
                    ));
                }
            }
            k => panic!("unknown row kind '{k}'"),
        }
    }
    for (case, (n, df, dp)) in &per_case {
        eprintln!("{case}: {n} rows, largest relative difference: f {df:.2e}, pdf {dp:.2e}");
    }
    assert_eq!(
        per_case.len(),
        bsdfs.len(),
        "every case has rows in the table"
    );
    assert!(
        failures.is_empty(),
        "{} of {} rows differ from Mitsuba:\n{}",
        failures.len(),
        rows.len(),
        failures[..failures.len().min(20)].join("\n")
    );
}
