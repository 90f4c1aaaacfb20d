"""What luz's stratified samplers gain over `independent`, per scene: relMSE at equal spp.

Usage:
    validation/.venv/bin/python validation/sampler_gain.py [--scenes PATTERN ...] [--spp 16,64]
        [--seeds 8] [--samplers sobol,multijitter] [--out validation/report/sampler_gain.md]

For every scene with a reference in validation/references/ (or those whose path contains one of
--scenes' substrings), renders it --seeds times (seeds 5000.., apart from the references') at each
spp with `independent` and with each of --samplers, and prints the ratio of the mean relMSE
against the reference, sampler ÷ independent, with a 95% bootstrap interval over the seeds (2000
resamples, fixed generator seed): below 1, the sampler reaches the same error with fewer samples.
luz alone (goal 5 of issue 14 asks for the gain of luz's own low-discrepancy sampler, `sobol`,
which Mitsuba lacks). The scene's `<sampler type=…>` is swapped in a copy written next to it (so
that its relative paths resolve) and removed afterwards; a scene whose sampler type is a
`$sampler` define gets `-D sampler=…` instead. Each render's sample count is exactly the spp asked
(`luz render --spp N`): stratified sets take the count as their planned size.
"""

import argparse
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import mitsuba_common as mc  # noqa: E402
from variance import all_references, bootstrap_ratio, rel_mse  # noqa: E402

ROOT = HERE.parent
LUZ = Path(os.environ.get("LUZ", ROOT / "target" / "release" / "luz"))
SAMPLER = re.compile(r'<sampler\s+type="([^"]*)"')


def render_set(scene, defines, sampler, spp, seeds, tmp):
    """relMSE-ready images: one luz render per seed of `scene` with `sampler`."""
    xml = scene.read_text()
    m = SAMPLER.search(xml)
    if m is None:
        raise SystemExit(f"sampler_gain.py: {scene} has no <sampler type=…>")
    defines = dict(defines)
    copy = None
    if m.group(1).startswith("$"):
        defines[m.group(1)[1:]] = sampler
        path = scene
    else:
        fd, name = tempfile.mkstemp(prefix=f".{scene.stem}.", suffix=f".{sampler}.xml", dir=scene.parent)
        with os.fdopen(fd, "w") as f:
            f.write(xml[:m.start(1)] + sampler + xml[m.end(1):])
        path = copy = Path(name)
    out = Path(tmp) / "img.exr"
    images = []
    try:
        for k in range(seeds):
            cmd = [str(LUZ), "render", str(path), "--spp", str(spp), "--seed", str(5000 + k), "-q", "-o", str(out)]
            for kv in defines.items():
                cmd += ["-D", "=".join(kv)]
            subprocess.run(cmd, check=True, capture_output=True)
            images.append(mc.read_exr(out))
    finally:
        if copy is not None:
            copy.unlink(missing_ok=True)
    return images


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scenes", nargs="*", help="only scenes whose path contains one of these")
    ap.add_argument("--spp", default="16,64")
    ap.add_argument("--seeds", type=int, default=8)
    ap.add_argument("--samplers", default="sobol,multijitter")
    ap.add_argument("--out", type=Path, default=HERE / "report" / "sampler_gain.md")
    args = ap.parse_args(argv)
    spps = [int(x) for x in args.spp.split(",")]
    samplers = args.samplers.split(",")
    rng = np.random.default_rng(12345)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name, scene, defines, ref_path in all_references():
            rel = str(scene.relative_to(ROOT))
            if args.scenes and not any(s in rel for s in args.scenes):
                continue
            ref = mc.read_exr(ref_path)
            for spp in spps:
                base = [rel_mse(i, ref) for i in render_set(scene, defines, "independent", spp, args.seeds, tmp)]
                for s in samplers:
                    errs = [rel_mse(i, ref) for i in render_set(scene, defines, s, spp, args.seeds, tmp)]
                    lo, hi = bootstrap_ratio(errs, base, rng)
                    ratio = float(np.mean(errs) / np.mean(base))
                    rows.append((name, spp, s, float(np.mean(base)), float(np.mean(errs)), ratio, lo, hi))
                    print(f"{name} {spp} spp: {s} ÷ independent {ratio:.3f} [{lo:.3f}, {hi:.3f}]", flush=True)
    lines = ["# What the stratified samplers gain over `independent`, per scene", "",
             f"`validation/sampler_gain.py --spp {args.spp} --seeds {args.seeds} --samplers {args.samplers}"
             f"{' --scenes ' + ' '.join(args.scenes) if args.scenes else ''}` (method in its docstring): "
             "luz's mean relMSE against the scene's reference over the seeds, sampler ÷ `independent` at "
             "equal spp, with 95% bootstrap intervals. Below 1: the sampler reaches the same error with "
             "fewer samples (at equal cost per sample: within 5%, ARCHITECTURE.md's sampler rows).", "",
             "| scene | spp | sampler | independent relMSE | sampler relMSE | ratio [95%] |",
             "|---|---|---|---|---|---|"]
    for name, spp, s, b, e, r, lo, hi in rows:
        lines.append(f"| {name} | {spp} | {s} | {b:.3e} | {e:.3e} | {r:.3f} [{lo:.3f}, {hi:.3f}] |")
    args.out.write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
