"""relMSE of luz and of Mitsuba 3 at equal spp against a scene's reference, with intervals.

Usage:
    validation/.venv/bin/python validation/variance.py SCENE.xml [--spp 16,64] [--seeds 8]
        [--variant llvm_ad_rgb] [-D key=value ...] [--mitsuba-D key=value ...] [--json OUT.json]

For each spp, renders the scene --seeds times with luz (`luz render --spp N --seed S`) and
with Mitsuba (`mi.render(scene, spp=N, seed=S)`), seeds 5000.. (apart from the references'),
and computes each render's relMSE against the scene's reference in validation/references/. Prints the mean relMSE per renderer and the ratio luz / Mitsuba with a
95% bootstrap interval over the seeds (2000 resamples, fixed generator seed): a ratio whose
interval lies above 1 means luz is noisier at equal spp. Both renderers see the same sampler
and render the same number of samples: Mitsuba's sampler rounds a requested N as it rounds
`sample_count` (`orthogonal`: 16 -> 25), and luz, whose `--spp N` renders exactly N, is given
that rounded count, so that the ratio compares equal spp (the rounded count is printed).
--mitsuba-D overrides a define for Mitsuba alone, to compare a sampler Mitsuba lacks (luz's
`sobol`) with one of Mitsuba's: `-D sampler=sobol --mitsuba-D sampler=multijitter`.
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import mitsuba_common as mc  # noqa: E402

ROOT = HERE.parent
LUZ = Path(os.environ.get("LUZ", ROOT / "target" / "release" / "luz"))


def rel_mse(img, ref):
    return float(np.mean((img - ref) ** 2 / (ref ** 2 + 0.01)))


def ref_for(scene):
    """The reference whose JSON names this scene (validation/references/*.json)."""
    want = Path(scene).resolve()
    for meta in sorted((HERE / "references").glob("*.json")):
        m = json.loads(meta.read_text())
        if (ROOT / m.get("scene", "")).resolve() == want and not m.get("defines"):
            return HERE / "references" / m["mean_exr"]
    raise SystemExit(f"variance.py: no reference without defines for {scene}; pass --ref")


def bootstrap_ratio(a, b, rng, n=2000):
    a, b = np.asarray(a), np.asarray(b)
    ia = rng.integers(0, len(a), (n, len(a)))
    ib = rng.integers(0, len(b), (n, len(b)))
    r = a[ia].mean(axis=1) / b[ib].mean(axis=1)
    return float(np.percentile(r, 2.5)), float(np.percentile(r, 97.5))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("scene")
    ap.add_argument("--spp", default="16,64")
    ap.add_argument("--seeds", type=int, default=8)
    ap.add_argument("--variant", default="llvm_ad_rgb")
    ap.add_argument("--ref", help="reference EXR (default: the one validation/references/*.json names)")
    ap.add_argument("-D", dest="defines", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--mitsuba-D", dest="mitsuba_defines", action="append", default=[],
                    metavar="KEY=VALUE", help="a define for Mitsuba only (overrides -D)")
    ap.add_argument("--json")
    args = ap.parse_args(argv)
    ref_path = Path(args.ref) if args.ref else ref_for(args.scene)
    ref = mc.read_exr(ref_path)
    if not mc.setup_variant(args.variant):
        raise SystemExit(f"variance.py: Mitsuba variant {args.variant} is not available")
    import mitsuba as mi

    defines = dict(d.split("=", 1) for d in args.defines + args.mitsuba_defines)
    scene = mi.load_file(str(args.scene), **defines)
    rng = np.random.default_rng(12345)
    out = {"scene": args.scene, "reference": str(ref_path), "variant": args.variant, "rows": []}
    print(f"{args.scene}: reference {ref_path.name}, {args.seeds} seeds per point")
    with tempfile.TemporaryDirectory() as tmp:
        exr = Path(tmp) / "luz.exr"
        sampler = scene.sensors()[0].sampler()
        for asked in (int(x) for x in args.spp.split(",")):
            # What mi.render(spp=asked) renders (its set_sample_count rounding).
            sampler.set_sample_count(asked)
            spp = sampler.sample_count()
            luz, mit = [], []
            for k in range(args.seeds):
                seed = 5000 + k
                cmd = [str(LUZ), "render", args.scene, "--spp", str(spp), "--seed", str(seed), "-q",
                       "-o", str(exr)]
                for d in args.defines:
                    cmd += ["-D", d]
                subprocess.run(cmd, check=True, capture_output=True)
                luz.append(rel_mse(mc.read_exr(exr), ref))
                img = np.array(mi.render(scene, spp=spp, seed=seed))[..., :3]
                mit.append(rel_mse(img, ref))
            ratio = np.mean(luz) / np.mean(mit)
            lo, hi = bootstrap_ratio(luz, mit, rng)
            shown = f"{asked:>5} spp" + (f" (rendered {spp})" if spp != asked else "")
            print(f"  {shown}: luz {np.mean(luz):.4e}  Mitsuba {np.mean(mit):.4e}  "
                  f"ratio {ratio:.3f} [{lo:.3f}, {hi:.3f}]", flush=True)
            out["rows"].append({"spp": spp, "asked": asked, "luz": luz, "mitsuba": mit, "ratio": ratio, "ci95": [lo, hi]})
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
