//! The same scene, spp and seed give a bit-identical image whatever the thread count.

use luz_tests::{render_file, root};

fn render_with_threads(threads: usize, seed: u64) -> Vec<f32> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        render_file(&root().join("scenes/cornell-box.xml"), &[], 4, seed)
            .image
            .data
    })
}

#[test]
fn thread_count_does_not_change_the_image() {
    let one = render_with_threads(1, 7);
    let two = render_with_threads(2, 7);
    let five = render_with_threads(5, 7);
    assert!(
        one.iter()
            .zip(&two)
            .all(|(a, b)| a.to_bits() == b.to_bits()),
        "1 vs 2 threads differ"
    );
    assert!(
        one.iter()
            .zip(&five)
            .all(|(a, b)| a.to_bits() == b.to_bits()),
        "1 vs 5 threads differ"
    );
    let other_seed = render_with_threads(2, 8);
    assert!(one != other_seed, "the seed must change the image");
}
