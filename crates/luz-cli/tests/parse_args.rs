//! `luz_cli::parse_args` over hostile argument vectors: none panics, and each gives an error or a
//! command whose values are valid (what the fuzz target of the argument parser checks at scale).

use luz_cli::{Command, parse_args};
use std::ffi::OsString;
use std::os::unix::ffi::OsStringExt;

/// Values that have broken or could break a parser: huge and negative numbers, empty strings,
/// malformed ranges and parts, control characters, long strings.
fn hostile_values() -> Vec<OsString> {
    let mut v: Vec<OsString> = [
        "",
        " ",
        "0",
        "-0",
        "1",
        "-1",
        "4294967295",
        "4294967296",
        "18446744073709551615",
        "18446744073709551616",
        "99999999999999999999999999999999",
        "1e30",
        "1e400",
        "-1e400",
        "nan",
        "NaN",
        "inf",
        "-inf",
        "0x10",
        "1.5",
        "0/0",
        "5/3",
        "3/3",
        "0/4294967295",
        "4294967295/4294967295",
        "/",
        "1/",
        "/1",
        "9..3",
        "3..3",
        "0..4294967295",
        "..",
        "1..",
        "..1",
        "a..b",
        "-1..5",
        "-1s",
        "0s",
        "1e400s",
        "1e30s",
        "1e-30s",
        "1ms",
        "1h",
        "999999999999h",
        "s",
        "ms",
        "1x",
        "=",
        "a",
        "a=",
        "=a",
        "a=b=c",
        "\0",
        "\n",
        "--",
        "-",
        "-D",
        "--spp",
        "\u{202e}x",
    ]
    .iter()
    .map(OsString::from)
    .collect();
    v.push(OsString::from("9".repeat(10_000)));
    v.push(OsString::from_vec(vec![0xff, 0xfe, 0x00, 0x80]));
    v.push(OsString::from_vec(b"a=\xff".to_vec()));
    v.push(OsString::from_vec(b"1\xffs".to_vec()));
    v
}

const RENDER_OPTIONS: &[&str] = &[
    "--spp",
    "--seed",
    "--threads",
    "--time",
    "-D",
    "--part",
    "--samples",
    "-o",
];

/// Asserts what a successful parse promises.
fn check_valid(c: &Command, argv: &[OsString]) {
    match c {
        Command::Render(r) => {
            if let Some(s) = r.spp {
                assert!((1..u32::MAX).contains(&s), "{argv:?}: --spp {s}");
            }
            if let Some(t) = r.threads {
                assert!(t >= 1, "{argv:?}");
            }
            if let Some(t) = r.time {
                assert!(!t.is_zero(), "{argv:?}");
            }
            if let Some((k, n)) = r.part {
                assert!(k < n, "{argv:?}: part {k}/{n}");
            }
            if let Some(s) = &r.samples {
                assert!(s.start < s.end, "{argv:?}: samples {s:?}");
            }
            assert!(r.define.iter().all(|(k, _)| !k.is_empty()), "{argv:?}");
        }
        Command::Merge(m) => assert!(!m.parts.is_empty(), "{argv:?}"),
        Command::Bsdf(_) | Command::Converge(_) => {}
    }
}

fn parse(argv: &[OsString]) -> Result<Command, clap::Error> {
    match std::panic::catch_unwind(|| parse_args(argv.iter().cloned())) {
        Ok(r) => r,
        Err(_) => panic!("parse_args panicked on {argv:?}"),
    }
}

fn argv(words: &[&OsString]) -> Vec<OsString> {
    std::iter::once(OsString::from("luz"))
        .chain(words.iter().map(|w| (*w).clone()))
        .collect()
}

#[test]
fn hostile_argument_vectors_give_an_error_or_a_valid_command() {
    let values = hostile_values();
    let os = |s: &str| OsString::from(s);
    let (render, scene) = (os("render"), os("s.xml"));
    let mut vectors: Vec<Vec<OsString>> = Vec::new();
    // Each render option with each hostile value, as `--opt value` and `--opt=value`.
    for opt in RENDER_OPTIONS {
        for v in &values {
            vectors.push(argv(&[&render, &scene, &os(opt), v]));
            let mut joined = os(opt);
            joined.push("=");
            joined.push(v);
            vectors.push(argv(&[&render, &scene, &joined]));
        }
    }
    // Hostile values where the scene, a subcommand or a part file goes.
    for v in &values {
        vectors.push(argv(&[v]));
        vectors.push(argv(&[&render, v]));
        vectors.push(argv(&[&os("merge"), v, &os("-o"), &os("m.exr")]));
        vectors.push(argv(&[&os("bsdf"), v, &os("--samples"), v]));
        vectors.push(argv(&[
            &os("converge"),
            &scene,
            &os("--ref"),
            v,
            &os("--spp-max"),
            v,
        ]));
    }
    // Option combinations and malformed shapes.
    for words in [
        vec!["render"],
        vec!["render", "s.xml", "-D"],
        vec!["render", "s.xml", "-Dx"],
        vec!["render", "s.xml", "-D", "x"],
        vec!["render", "s.xml", "-D=x"],
        vec!["render", "s.xml", "--part", "0/2", "--samples", "0..4"],
        vec!["render", "s.xml", "--spp", "4", "--spp", "8"],
        vec!["render", "s.xml", "--time", "-1s"],
        vec!["render", "s.xml", "--time=-1s"],
        vec!["render", "s.xml", "--frobnicate"],
        vec!["render", "s.xml", "extra"],
        vec!["merge"],
        vec!["merge", "-o", "x.exr"],
        vec!["merge", "a.exr", "--raw", "--partial"],
        vec!["bsdf", "--file", "s.xml"],
        vec!["bsdf", "--id", "x"],
        vec!["bsdf", "<bsdf/>", "--file", "s.xml", "--id", "x"],
        vec!["bsdf", "--theta", "nan"],
        vec!["--help"],
        vec!["render", "--help"],
        vec!["--version"],
        vec![],
    ] {
        let w: Vec<OsString> = words.iter().map(|s| os(s)).collect();
        vectors.push(argv(&w.iter().collect::<Vec<_>>()));
    }
    assert!(vectors.len() > 300, "{} vectors", vectors.len());

    let (mut ok, mut err) = (0, 0);
    for v in &vectors {
        match parse(v) {
            Ok(c) => {
                check_valid(&c, v);
                ok += 1;
            }
            Err(e) => {
                // The message clap prints renders without panicking too.
                let _ = e.render().to_string();
                err += 1;
            }
        }
    }
    assert!(ok > 20 && err > 200, "{ok} parsed, {err} refused");
}

#[test]
fn values_luz_cannot_use_are_refused_by_the_parser() {
    let refused = |words: &[&str], needle: &str| {
        let v: Vec<OsString> = std::iter::once("luz")
            .chain(words.iter().copied())
            .map(OsString::from)
            .collect();
        let e = parse(&v).expect_err(&format!("{words:?} should be refused"));
        let text = e.render().to_string();
        assert!(text.contains(needle), "{words:?}: {text}");
    };
    refused(&["render", "s.xml", "--part", "0/0"], "does not exist");
    refused(&["render", "s.xml", "--part", "5/3"], "does not exist");
    refused(&["render", "s.xml", "--samples", "9..3"], "empty");
    refused(&["render", "s.xml", "--time=-1s"], "positive");
    refused(&["render", "s.xml", "--time", "1e400s"], "too long");
    refused(&["render", "s.xml", "--time", "1e30s"], "too long");
    refused(&["render", "s.xml", "--spp", "0"], "spp");
    refused(&["render", "s.xml", "--spp", "4294967296"], "spp");
    refused(&["render", "s.xml", "--threads", "0"], "at least 1");
    refused(&["render", "s.xml", "-D", "novalue"], "name=value");
    let ok: Vec<OsString> = [
        "luz", "render", "s.xml", "--spp", "8", "--time", "1e3s", "--part", "1/2", "-D", "a=b",
    ]
    .iter()
    .map(OsString::from)
    .collect();
    match parse(&ok) {
        Ok(Command::Render(r)) => {
            assert_eq!(r.spp, Some(8));
            assert_eq!(r.time, Some(std::time::Duration::from_secs(1000)));
            assert_eq!(r.part, Some((1, 2)));
            assert_eq!(r.define, vec![("a".to_string(), "b".to_string())]);
        }
        other => panic!("{other:?}"),
    }
}
