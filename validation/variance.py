"""relMSE of luz and of Mitsuba 3 at equal spp against a scene's reference, with intervals.

Usage:
    validation/.venv/bin/python validation/variance.py SCENE.xml [--spp 16,64] [--seeds 8]
        [--variant llvm_ad_rgb] [-D key=value ...] [--mitsuba-D key=value ...] [--ref REF.exr]
        [--json OUT.json]
    validation/.venv/bin/python validation/variance.py --all [--table validation/report/variance.md]

For each spp, renders the scene --seeds times with luz (`luz render --spp N --seed S`) and
with Mitsuba (`mi.render(scene, spp=N, seed=S)`), seeds 5000.. (apart from the references'),
and computes each render's relMSE against the scene's reference in validation/references/. Prints the mean relMSE per renderer and the ratio luz / Mitsuba with a
95% bootstrap interval over the seeds (2000 resamples, fixed generator seed): a ratio whose
interval lies above 1 means luz is noisier at equal spp. The ratio of the median relMSEs is
printed too: where rare, very bright samples (caustics of small lights seen through
near-specular surfaces) make the per-render relMSE heavy-tailed, the mean over a few renders
is decided by how many fireflies each renderer happened to draw, and the median compares the
estimators' ordinary noise. Both renderers see the same sampler and render the same number
of samples: Mitsuba's sampler rounds a requested N as it rounds `sample_count` (`orthogonal`:
16 -> 25), and luz, whose `--spp N` renders exactly N, is given that rounded count, so that the
ratio compares equal spp (the rounded count is printed). --mitsuba-D overrides a define for
Mitsuba alone, to compare a sampler Mitsuba lacks (luz's `sobol`) with one of Mitsuba's:
`-D sampler=sobol --mitsuba-D sampler=multijitter`.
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


def bootstrap_ratio(a, b, rng, stat=np.mean, n=2000):
    a, b = np.asarray(a), np.asarray(b)
    ia = rng.integers(0, len(a), (n, len(a)))
    ib = rng.integers(0, len(b), (n, len(b)))
    r = stat(a[ia], axis=1) / stat(b[ib], axis=1)
    return float(np.percentile(r, 2.5)), float(np.percentile(r, 97.5))


def measure(mi, variant, scene_path, defines, ref, spps, seeds, rng, log, mitsuba_defines=None):
    """relMSE per seed of luz and Mitsuba at each spp, with the ratios and their intervals."""
    scene = mi.load_file(str(scene_path), **{**defines, **(mitsuba_defines or {})})
    sampler = scene.sensors()[0].sampler()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        exr = Path(tmp) / "luz.exr"
        for asked in spps:
            # What mi.render(spp=asked) renders (its set_sample_count rounding).
            sampler.set_sample_count(asked)
            spp = sampler.sample_count()
            luz, mit = [], []
            for k in range(seeds):
                seed = 5000 + k
                cmd = [str(LUZ), "render", str(scene_path), "--spp", str(spp), "--seed", str(seed), "-q",
                       "-o", str(exr)]
                for kv in defines.items():
                    cmd += ["-D", "=".join(kv)]
                subprocess.run(cmd, check=True, capture_output=True)
                luz.append(rel_mse(mc.read_exr(exr), ref))
                img = np.array(mi.render(scene, spp=spp, seed=seed))[..., :3]
                mit.append(rel_mse(img, ref))
            ratio = np.mean(luz) / np.mean(mit)
            lo, hi = bootstrap_ratio(luz, mit, rng)
            mratio = np.median(luz) / np.median(mit)
            mlo, mhi = bootstrap_ratio(luz, mit, rng, np.median)
            shown = f"{asked:>5} spp" + (f" (rendered {spp})" if spp != asked else "")
            log(f"  {shown}: mean relMSE luz {np.mean(luz):.4e}  Mitsuba {np.mean(mit):.4e}  "
                f"ratio {ratio:.3f} [{lo:.3f}, {hi:.3f}];  median ratio {mratio:.3f} [{mlo:.3f}, {mhi:.3f}]")
            rows.append({"spp": spp, "asked": asked, "luz": luz, "mitsuba": mit, "ratio": ratio, "ci95": [lo, hi],
                         "median_ratio": mratio, "median_ci95": [mlo, mhi]})
    return rows


def all_references():
    """(name, scene path, defines, reference EXR) of every reference in validation/references."""
    for meta in sorted((HERE / "references").glob("*.json")):
        m = json.loads(meta.read_text())
        yield meta.stem, ROOT / m["scene"], m.get("defines") or {}, HERE / "references" / m["mean_exr"]


def write_table(path, results, args):
    lines = ["# relMSE at equal spp: luz against Mitsuba 3", "",
             f"`validation/variance.py --all --spp {args.spp} --seeds {args.seeds}` against Mitsuba "
             f"{args.variant}; per scene and spp the mean (and the median) over {args.seeds} renders per "
             "renderer of the relMSE against the scene's reference, luz ÷ Mitsuba, with 95% bootstrap "
             "intervals over the seeds (2000 resamples). Below 1: luz is less noisy at equal spp. "
             "Scenes whose BSDFs Mitsuba renders through validation/mitsuba_plugins.py are marked (py): "
             "those are luz's models in Python, same estimator.", "",
             "| scene | spp | luz relMSE | Mitsuba relMSE | ratio of means [95%] | ratio of medians [95%] |",
             "|---|---|---|---|---|---|"]
    for name, py, rows in results:
        for r in rows:
            lines.append(f"| {name}{' (py)' if py else ''} | {r['spp']} | {np.mean(r['luz']):.3e} | "
                         f"{np.mean(r['mitsuba']):.3e} | {r['ratio']:.3f} [{r['ci95'][0]:.3f}, {r['ci95'][1]:.3f}] | "
                         f"{r['median_ratio']:.3f} [{r['median_ci95'][0]:.3f}, {r['median_ci95'][1]:.3f}] |")
    Path(path).write_text("\n".join(lines) + "\n")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("scene", nargs="?")
    ap.add_argument("--all", action="store_true", help="every scene with a reference; writes --table")
    ap.add_argument("--table", default=str(HERE / "report" / "variance.md"))
    ap.add_argument("--spp", default="16,64")
    ap.add_argument("--seeds", type=int, default=8)
    ap.add_argument("--variant", default="llvm_ad_rgb")
    ap.add_argument("--ref", help="reference EXR (default: the one validation/references/*.json names)")
    ap.add_argument("-D", dest="defines", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--mitsuba-D", dest="mitsuba_defines", action="append", default=[],
                    metavar="KEY=VALUE", help="a define for Mitsuba only (overrides -D)")
    ap.add_argument("--json")
    args = ap.parse_args(argv)
    if not args.all and not args.scene:
        ap.error("give a scene or --all")
    if not mc.setup_variant(args.variant):
        raise SystemExit(f"variance.py: Mitsuba variant {args.variant} is not available")
    import mitsuba as mi

    plugins = HERE / "mitsuba_plugins.py"
    if plugins.is_file():
        import mitsuba_plugins
        mitsuba_plugins.register()
    spps = [int(x) for x in args.spp.split(",")]
    rng = np.random.default_rng(12345)

    def log(msg):
        print(msg, flush=True)

    if args.all:
        results = []
        for name, scene, defines, ref in all_references():
            xml = scene.read_text()
            py = any(f'type="{t}"' in xml for t in ("phong", "blinn", "ward", "cooktorrance"))
            log(f"{name}: {scene.relative_to(ROOT)} {defines or ''}")
            rows = measure(mi, args.variant, scene, defines, mc.read_exr(ref), spps, args.seeds, rng, log)
            results.append((name, py, rows))
            write_table(args.table, results, args)
        if args.json:
            Path(args.json).write_text(json.dumps([{"name": n, "py": p, "rows": r} for n, p, r in results]))
        return
    ref_path = Path(args.ref) if args.ref else ref_for(args.scene)
    defines = dict(d.split("=", 1) for d in args.defines)
    log(f"{args.scene}: reference {ref_path.name}, {args.seeds} seeds per point")
    mdefines = dict(d.split("=", 1) for d in args.mitsuba_defines)
    rows = measure(mi, args.variant, Path(args.scene), defines, mc.read_exr(ref_path), spps, args.seeds, rng, log,
                   mdefines)
    if args.json:
        Path(args.json).write_text(json.dumps({"scene": args.scene, "reference": str(ref_path),
                                               "variant": args.variant, "rows": rows}, indent=1))


if __name__ == "__main__":
    main()
