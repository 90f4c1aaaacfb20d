//! What the `luz` binary's integration tests share: a scratch directory, running the binary,
//! and assertions on its exit and its EXR headers. Each test file uses a part of it.
#![allow(dead_code)]

use luz_render::image_io::read_exr_attributes;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// A fresh directory per test, removed when the test ends.
pub struct TempDir(pub PathBuf);

impl TempDir {
    /// `$TMP/luz-{prefix}-{pid}-{name}`, emptied.
    pub fn new(prefix: &str, name: &str) -> Self {
        let dir = std::env::temp_dir().join(format!("luz-{prefix}-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("create the test directory");
        TempDir(dir)
    }

    pub fn path(&self, name: &str) -> PathBuf {
        self.0.join(name)
    }

    pub fn write(&self, name: &str, text: &str) -> PathBuf {
        let p = self.path(name);
        std::fs::write(&p, text).expect("write a test file");
        p
    }

    /// The names in the directory, sorted.
    pub fn entries(&self) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(&self.0)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[track_caller]
    pub fn assert_no_temporary_files(&self) {
        let e = self.entries();
        assert!(
            !e.iter().any(|n| n.ends_with(".tmp") || n.ends_with(".bak")),
            "temporary files left: {e:?}"
        );
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// `luz ARGS` in `dir`, not yet run.
pub fn luz_cmd(dir: &TempDir, args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_luz"));
    c.current_dir(&dir.0).args(args);
    c
}

/// Runs `luz ARGS` in `dir`.
pub fn luz(dir: &TempDir, args: &[&str]) -> Output {
    luz_cmd(dir, args).output().expect("run luz")
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[track_caller]
pub fn assert_success(o: &Output) {
    assert!(
        o.status.success(),
        "luz failed with {:?}\nstdout: {}\nstderr: {}",
        o.status,
        String::from_utf8_lossy(&o.stdout),
        stderr(o)
    );
}

/// Asserts that luz failed cleanly (an error, not a panic) with `needles` on stderr.
#[track_caller]
pub fn assert_error(o: &Output, needles: &[&str]) {
    let err = stderr(o);
    assert!(!o.status.success(), "luz should have failed; stderr: {err}");
    assert!(!err.contains("panicked"), "luz panicked: {err}");
    assert!(err.contains("error"), "no error message: {err}");
    for n in needles {
        assert!(err.contains(n), "expected '{n}' on stderr: {err}");
    }
}

/// The EXR header attribute `key` of `file`, as text.
pub fn attr(file: &Path, key: &str) -> String {
    let attrs = read_exr_attributes(file).unwrap_or_else(|e| panic!("{e}"));
    match attrs.iter().find(|(k, _)| k == key) {
        Some((_, v)) => v.clone(),
        None => panic!("no attribute {key} in {}: {attrs:?}", file.display()),
    }
}
