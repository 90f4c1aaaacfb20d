"""luz and Mitsuba 3 side by side from Python: the same XML rendered by both, as NumPy arrays,
compared by luz's block bias test.

    validation/.venv/bin/pip install ./crates/luz-py          # once: luz into the Mitsuba venv
    validation/.venv/bin/python validation/luz_vs_mitsuba.py scenes/cornell-box.xml \
        [--spp 16] [--passes 8] [--blocks 16] [--variant scalar_rgb] [-D name=value] [--out DIR]

Each renderer renders the scene `--passes` times with different seeds at `--spp` samples per
pixel (independent estimates, so each side's variance is measured). `luz.bias_test` then runs a
Welch t-test on every `--blocks`² pixel block and RGB channel at a familywise α = 0.01
(Bonferroni) — the verdict luz's Rust tests against the committed references use. Writes
DIR/NAME.luz.exr and DIR/NAME.mitsuba.exr (the means of the passes) and DIR/NAME.side-by-side.png
(luz left, Mitsuba right, |difference| × 10 below), and prints per-channel means, timings and the
verdict. Exit code 0 when the test passes, 1 when it finds a biased block.
"""

import argparse
import sys
import time
from pathlib import Path

import numpy as np

import luz
from mitsuba_common import LLVM_VARIANT, REPO_ROOT, SCALAR_VARIANT, mi, setup_variant


def parse_defines(items):
    defines = {}
    for item in items or []:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise SystemExit(f"luz_vs_mitsuba.py: -D expects name=value, got {item!r}")
        defines[key] = value
    return defines


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scene")
    ap.add_argument("--spp", type=int, default=16, help="samples per pixel of each pass")
    ap.add_argument("--passes", type=int, default=8, help="independent renders per renderer (≥ 2)")
    ap.add_argument("--blocks", type=int, default=16, help="block side of the bias test, pixels")
    ap.add_argument("--variant", default=None, help=f"Mitsuba variant (default {LLVM_VARIANT} if it works, else {SCALAR_VARIANT})")
    ap.add_argument("-D", dest="defines", action="append", help="scene parameter name=value (both renderers)")
    ap.add_argument("--out", default=str(REPO_ROOT / "out"), help="output folder")
    args = ap.parse_args(argv)
    if args.passes < 2:
        raise SystemExit("luz_vs_mitsuba.py: --passes must be at least 2")

    scene_path = Path(args.scene)
    defines = parse_defines(args.defines)
    variant = args.variant or (LLVM_VARIANT if setup_variant(LLVM_VARIANT) else SCALAR_VARIANT)
    if not setup_variant(variant):
        raise SystemExit(f"luz_vs_mitsuba.py: Mitsuba variant {variant!r} is not available")
    import mitsuba_plugins  # luz's classic models (phong, blinn, ward, cooktorrance) for Mitsuba

    mitsuba_plugins.register()

    # luz
    scene = luz.load_file(scene_path, **defines)
    t0 = time.perf_counter()
    ours = [luz.render(scene, spp=args.spp, seed=1000 + k) for k in range(args.passes)]
    t_luz = time.perf_counter() - t0

    # Mitsuba, the same file and defines
    mscene = mi.load_file(str(scene_path), **defines)
    t0 = time.perf_counter()
    theirs = [
        np.array(mi.render(mscene, spp=args.spp, seed=2000 + k), dtype=np.float32)
        for k in range(args.passes)
    ]
    t_mi = time.perf_counter() - t0

    report = luz.bias_test(ours, theirs, blocks=args.blocks)

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    name = scene_path.stem
    ours_mean = np.mean([np.asarray(x)[..., :3] for x in ours], axis=0)
    theirs_mean = np.mean([x[..., :3] for x in theirs], axis=0)
    luz.write(out / f"{name}.luz.exr", ours_mean)
    luz.write(out / f"{name}.mitsuba.exr", theirs_mean)
    diff = np.clip(np.abs(ours_mean - theirs_mean) * 10.0, 0.0, 1.0)
    side = np.concatenate(
        [np.concatenate([ours_mean, theirs_mean], axis=1), np.concatenate([diff, np.zeros_like(diff)], axis=1)],
        axis=0,
    )
    luz.write(out / f"{name}.side-by-side.png", side)

    total = args.spp * args.passes
    print(f"{scene_path}: {ours[0].shape[1]}x{ours[0].shape[0]}, {args.passes} passes of {args.spp} spp each side")
    print(f"  luz     {t_luz:7.2f} s   mean RGB {np.round(ours_mean.mean(axis=(0, 1)), 5)}")
    print(f"  mitsuba {t_mi:7.2f} s   mean RGB {np.round(theirs_mean.mean(axis=(0, 1)), 5)}   ({variant}, {mi.__version__})")
    print(f"  {total} spp per side; luz/mitsuba time ratio {t_luz / t_mi:.2f} (this machine, now)")
    print(f"  bias test: {report}")
    for f in report.failures[:8]:
        print(f"    biased block ({f[0]}, {f[1]}) channel {f[2]}: p = {f[3]:.2e}, luz {f[4]:.5f}, mitsuba {f[5]:.5f}")
    print(f"  wrote {out / (name + '.side-by-side.png')} (luz | Mitsuba, |difference| x 10 below)")
    return 0 if report.passed else 1


if __name__ == "__main__":
    sys.exit(main())
