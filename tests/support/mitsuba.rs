//! What the `tests/*_vs_mitsuba.rs` files share: loading a committed Mitsuba reference
//! (`validation/references/NAME.*`, made by `validation/reference.py`) with its staleness check,
//! rendering luz's independent passes as block means, and the two checks every comparison
//! makes (per-channel image means, and the block bias test of `luz_validate`).

use crate::{json_field, render_loaded, root};
use luz_render::image_io::read_exr;
use luz_validate::{BiasReport, Blocks, block_means, coarsen, scene_hash, split_passes};
use std::path::Path;

/// A Mitsuba reference: its per-channel image mean and its passes' block means.
pub struct Reference {
    pub mean: [f64; 3],
    /// One entry per Mitsuba pass, at the reference's own `block` side.
    pub passes: Vec<Blocks>,
    pub block: u32,
}

impl Reference {
    /// `validation/references/{name}.*` for the scene at `scene` (relative to the repository
    /// root). Panics if the reference is stale (the scene, a file it uses, or the Mitsuba
    /// plugins it needs changed since it was rendered), naming the command that re-renders it.
    pub fn load(name: &str, scene: &str) -> Reference {
        let dir = root().join("validation/references");
        let json = std::fs::read_to_string(dir.join(format!("{name}.json")))
            .unwrap_or_else(|e| panic!("reference json for {name}: {e}"));
        assert_eq!(
            json_field(&json, "scene_hash"),
            scene_hash(&root().join(scene)).unwrap(),
            "the reference is stale: run validation/.venv/bin/python validation/reference.py \
             {scene} --spp {} --passes {} --out validation/references/{name}.exr",
            json_field(&json, "spp"),
            json_field(&json, "passes"),
        );
        let passes: usize = json_field(&json, "passes").parse().unwrap();
        let block: u32 = json_field(&json, "block").parse().unwrap();
        let mean = read_exr(&dir.join(json_field(&json, "mean_exr")))
            .unwrap()
            .channel_means();
        let stacked = read_exr(&dir.join(json_field(&json, "passes_exr"))).unwrap();
        Reference {
            mean,
            passes: split_passes(&stacked, passes).unwrap(),
            block,
        }
    }

    /// The passes' block means over `side × side` pixels (a multiple of the reference's block).
    pub fn blocks(&self, side: u32) -> Vec<Blocks> {
        coarsen_all(&self.passes, (side / self.block) as usize)
    }
}

fn coarsen_all(blocks: &[Blocks], factor: usize) -> Vec<Blocks> {
    blocks.iter().map(|b| coarsen(b, factor)).collect()
}

/// luz's independent renders of one scene: per pass, block means and the image mean.
pub struct Renders {
    blocks: Vec<Blocks>,
    block: u32,
    pub pass_means: Vec<[f64; 3]>,
}

impl Renders {
    /// `passes` renders of `spp` samples (seeds `seed`, `seed + 1`, …) of the scene file
    /// `scene` (relative to the root) or, with `xml`, of that text resolved in the scene's
    /// folder; block means at `block` pixels (the reference's). Asserts no NaN/Inf sample.
    pub fn render(
        scene: &str,
        xml: Option<&str>,
        passes: u64,
        spp: u32,
        seed: u64,
        block: u32,
    ) -> Renders {
        let path = root().join(scene);
        let loaded = match xml {
            None => luz_scene::load_file(&path, &[]),
            Some(x) => luz_scene::load_str(
                x,
                &format!("{scene} (modified)"),
                path.parent().unwrap_or(Path::new(".")),
                &[],
            ),
        }
        .unwrap_or_else(|e| panic!("{e}"));
        let (blocks, pass_means) = (0..passes)
            .map(|k| {
                let out = render_loaded(&loaded, spp, seed + k);
                assert_eq!(out.stats.nonfinite, 0, "{scene}: NaN/Inf samples");
                (block_means(&out.image, block), out.image.channel_means())
            })
            .unzip();
        Renders {
            blocks,
            block,
            pass_means,
        }
    }

    /// The per-channel image mean over all passes.
    pub fn mean(&self) -> [f64; 3] {
        let n = self.pass_means.len() as f64;
        [0, 1, 2].map(|c| self.pass_means.iter().map(|m| m[c]).sum::<f64>() / n)
    }

    /// The passes' block means over `side × side` pixels.
    pub fn blocks(&self, side: u32) -> Vec<Blocks> {
        coarsen_all(&self.blocks, (side / self.block) as usize)
    }
}

/// Asserts that every channel of `ours` is within `tol` (relative) of `reference`, printing both.
pub fn assert_means_within(label: &str, ours: [f64; 3], reference: [f64; 3], tol: f64) {
    for c in 0..3 {
        let rel = ours[c] / reference[c] - 1.0;
        eprintln!(
            "{label} channel {c}: luz {:.6} mitsuba {:.6} ({:+.3}%)",
            ours[c],
            reference[c],
            100.0 * rel
        );
        assert!(
            rel.abs() < tol,
            "{label}: channel {c} mean differs by {:.3}%",
            100.0 * rel
        );
    }
}

/// Prints a bias test's outcome on one line.
pub fn print_report(label: &str, r: &BiasReport) {
    eprintln!(
        "{label}: {} of {} block tests fail, min p {:.3e} at {:?}",
        r.failures.len(),
        r.tests,
        r.min_p,
        r.min_at
    );
}

/// Asserts that a bias test passed, listing the first biased blocks if not.
pub fn assert_unbiased(label: &str, r: &BiasReport) {
    print_report(label, r);
    assert!(
        r.passed(),
        "{label}: biased blocks (x, y, channel, p, luz, mitsuba): {:?}",
        &r.failures[..r.failures.len().min(8)]
    );
}
