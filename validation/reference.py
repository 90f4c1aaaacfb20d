"""Render a high-sample-count Mitsuba 3 reference image of a scene, with a variance estimate.

Usage:
    validation/.venv/bin/python validation/reference.py SCENE.xml \
        [--spp 4096] [--passes 16] [--out validation/references/NAME.exr] \
        [--variant llvm_ad_rgb] [--seed-base 0] [--force] [-D key=value ...]

The scene is loaded with mi.load_file(SCENE, **defines) and rendered `passes` times
with spp/passes samples per pixel each, pass i using seed seed_base + i. Written:

    NAME.exr      mean of the passes (float32 RGB EXR)
    NAME.var.exr  per-pixel variance OF THE MEAN: sample variance over passes / passes
    NAME.passes.exr  each pass's means over --block x --block pixel blocks, passes stacked
                  vertically (pass i is rows i*H/block ...), so tests can estimate block variances
    NAME.json     {mitsuba_version, variant, spp, passes, seed_base, scene, scene_hash,
                   width, height, wall_seconds, defines, ...}

`scene` in the JSON is the path relative to the repository root (absolute if the
scene lies outside it); `scene_hash` covers only content (XML bytes and referenced
files), so moving a scene keeps the hash, and re-running after a move only rewrites
the path in the JSON without rendering again.

If NAME.json already matches (scene_hash, spp, passes, seed_base, variant and
defines) and both EXRs exist, "up to date" is printed and nothing is rendered;
--force renders anyway. The default variant is llvm_ad_rgb when it can be set up,
scalar_rgb otherwise. --out defaults to validation/references/<scene stem>.exr.
"""

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from mitsuba_common import (
    LLVM_VARIANT,
    REPO_ROOT,
    SCALAR_VARIANT,
    mi,
    scene_hash,
    setup_variant,
    write_exr,
)


def parse_defines(items):
    """Turn ["key=value", ...] into a sorted dict of strings."""
    defines = {}
    for item in items or []:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise SystemExit(f"reference.py: -D expects key=value, got {item!r}")
        defines[key] = value
    return dict(sorted(defines.items()))


def repo_relative(path):
    """POSIX path relative to the repository root, or absolute if outside it."""
    path = Path(path).resolve()
    try:
        return path.relative_to(REPO_ROOT).as_posix()
    except ValueError:
        return path.as_posix()


def output_paths(out):
    """(mean.exr, var.exr, json) for an --out of the form DIR/NAME.exr."""
    out = Path(out)
    base = out.with_suffix("") if out.suffix.lower() == ".exr" else out
    return (base.with_name(base.name + ".exr"),
            base.with_name(base.name + ".var.exr"),
            base.with_name(base.name + ".json"))


def load_if_up_to_date(json_path, exr_paths, expected):
    """The metadata in json_path if its recorded inputs equal `expected` and the EXRs exist, else None."""
    if not json_path.is_file() or not all(p.is_file() for p in exr_paths):
        return None
    try:
        meta = json.loads(json_path.read_text())
    except (OSError, ValueError):
        return None
    return meta if all(meta.get(k) == v for k, v in expected.items()) else None


def choose_variant(requested):
    """Set up the requested variant, or the default (LLVM if possible); return its name."""
    if requested:
        if not setup_variant(requested):
            raise SystemExit(f"reference.py: variant {requested!r} is not available here")
        return requested
    if setup_variant(LLVM_VARIANT):
        return LLVM_VARIANT
    if not setup_variant(SCALAR_VARIANT):
        raise SystemExit("reference.py: could not set up scalar_rgb")
    return SCALAR_VARIANT


def block_means(img, block):
    """Means over block x block pixel squares (trailing partial blocks dropped)."""
    h, w = img.shape[0] // block, img.shape[1] // block
    return img[:h * block, :w * block].reshape(h, block, w, block, -1).mean(axis=(1, 3))


def render_passes(scene_path, defines, spp_per_pass, passes, seed_base, block):
    """Render the passes; return (mean HxWx3, variance of the mean HxWx3, per-pass block means
    stacked vertically) as float64."""
    scene = mi.load_file(str(scene_path), **defines)
    mean = m2 = None
    blocks = []
    start = time.perf_counter()
    for i in range(passes):
        seed = seed_base + i
        t0 = time.perf_counter()
        img = np.array(mi.render(scene, spp=spp_per_pass, seed=seed), dtype=np.float64)
        if img.ndim != 3 or img.shape[2] < 3:
            raise SystemExit(f"reference.py: unexpected image shape {img.shape}")
        if img.shape[2] > 3 and i == 0:
            print(f"  note: film has {img.shape[2]} channels, keeping the first 3 (RGB)")
        img = img[:, :, :3]
        blocks.append(block_means(img, block))
        # Welford's running mean / sum of squared deviations.
        if mean is None:
            mean = np.zeros_like(img)
            m2 = np.zeros_like(img)
        delta = img - mean
        mean += delta / (i + 1)
        m2 += delta * (img - mean)
        now = time.perf_counter()
        elapsed = now - start
        eta = elapsed / (i + 1) * (passes - i - 1)
        print(f"  pass {i + 1}/{passes} (seed {seed}, {spp_per_pass} spp): {now - t0:.2f} s, "
              f"elapsed {elapsed:.1f} s, eta {eta:.1f} s", flush=True)
    var_of_mean = m2 / (passes - 1) / passes
    return mean, var_of_mean, np.concatenate(blocks, axis=0)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("scene", help="Mitsuba 3 XML scene")
    ap.add_argument("--spp", type=int, default=4096, help="total samples per pixel (default 4096)")
    ap.add_argument("--passes", type=int, default=16, help="independent passes (default 16)")
    ap.add_argument("--block", type=int, default=8,
                    help="side of the pixel blocks whose per-pass means go to NAME.passes.exr, stacked "
                         "vertically in pass order, for block-level bias tests (default 8)")
    ap.add_argument("--out", help="output mean EXR (default validation/references/<stem>.exr)")
    ap.add_argument("--variant", help="Mitsuba variant (default llvm_ad_rgb if available, else scalar_rgb)")
    ap.add_argument("--seed-base", type=int, default=0, help="seed of the first pass (default 0)")
    ap.add_argument("--force", action="store_true", help="render even if the JSON is up to date")
    ap.add_argument("-D", dest="defines", action="append", metavar="KEY=VALUE",
                    help="scene parameter passed to mi.load_file (repeatable)")
    args = ap.parse_args(argv)

    scene_path = Path(args.scene)
    if not scene_path.is_file():
        raise SystemExit(f"reference.py: no such scene: {scene_path}")
    if args.passes < 2:
        raise SystemExit("reference.py: --passes must be at least 2 to estimate a variance")
    if args.spp < args.passes or args.spp % args.passes:
        raise SystemExit(f"reference.py: --spp ({args.spp}) must be a positive multiple of --passes ({args.passes})")
    defines = parse_defines(args.defines)
    out = Path(args.out) if args.out else REPO_ROOT / "validation" / "references" / (scene_path.stem + ".exr")
    mean_path, var_path, json_path = output_paths(out)

    variant = choose_variant(args.variant)
    if (Path(__file__).resolve().parent / "mitsuba_plugins.py").is_file():
        import mitsuba_plugins  # luz's models Mitsuba lacks (phong, blinn, ward, cooktorrance)
        mitsuba_plugins.register()
    digest = scene_hash(scene_path)
    expected = {
        "scene_hash": digest,
        "spp": args.spp,
        "passes": args.passes,
        "seed_base": args.seed_base,
        "variant": variant,
        "defines": defines,
        "block": args.block,
    }
    scene_rel = repo_relative(scene_path)
    meta = None if args.force else load_if_up_to_date(json_path, (mean_path, var_path), expected)
    if meta is not None:
        if meta.get("scene") != scene_rel:
            # Same content under a new path (e.g. the scene was moved): just record the new path.
            meta["scene"] = scene_rel
            json_path.write_text(json.dumps(meta, indent=2) + "\n")
            print(f"{mean_path}: up to date (scene path updated to {scene_rel})")
        else:
            print(f"{mean_path}: up to date")
        return 0

    spp_per_pass = args.spp // args.passes
    print(f"{scene_path} -> {mean_path}: {variant}, {args.spp} spp as {args.passes} passes "
          f"of {spp_per_pass}", flush=True)
    json_path.unlink(missing_ok=True)  # never leave a JSON that vouches for half-written images
    t0 = time.perf_counter()
    mean, var_of_mean, pass_blocks = render_passes(scene_path, defines, spp_per_pass, args.passes,
                                                   args.seed_base, args.block)
    wall = time.perf_counter() - t0

    write_exr(mean_path, mean.astype(np.float32))
    write_exr(var_path, var_of_mean.astype(np.float32))
    passes_path = mean_path.with_name(mean_path.name[:-len(".exr")] + ".passes.exr")
    write_exr(passes_path, pass_blocks.astype(np.float32))
    height, width = mean.shape[:2]
    meta = {
        "mitsuba_version": mi.__version__,
        "variant": variant,
        "spp": args.spp,
        "passes": args.passes,
        "spp_per_pass": spp_per_pass,
        "seed_base": args.seed_base,
        "scene": scene_rel,
        "scene_hash": digest,
        "width": width,
        "height": height,
        "wall_seconds": round(wall, 3),
        "defines": defines,
        "mean_exr": mean_path.name,
        "variance_exr": var_path.name,
        "passes_exr": passes_path.name,
        "block": args.block,
    }
    json_path.write_text(json.dumps(meta, indent=2) + "\n")
    print(f"wrote {mean_path}, {var_path.name}, {json_path.name} in {wall:.1f} s "
          f"(mean pixel {mean.mean():.5f}, mean std-error {np.sqrt(var_of_mean).mean():.5f})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
