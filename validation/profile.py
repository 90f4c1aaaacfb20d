"""Where each scene's render time goes: instructions per sample by stage, for every scene.

Usage:
    validation/.venv/bin/python validation/profile.py [--scenes PATTERN ...] [--samples 40000]
        [--out validation/report/profile.md] [--relabel]

For every scene under scenes/ (or those whose path contains one of --scenes' substrings) it
renders about --samples samples (spp rounded up from the film size, at least --min-spp) with the release binary
under callgrind (`valgrind --tool=callgrind`, one thread; instruction counts repeat exactly,
unlike times on a shared machine) and splits the sampling loop's instructions by the functions
it calls (callgrind's inclusive cost of each direct callee):

  closest hit   `Scene::intersect` (its general and in-loop forms, and `intersect_passable`:
                volpath's shadow rays through null surfaces)
  shadow ray    `Scene::unoccluded` / `occluded` (its forms, with the shadow ray's spawn)
  interaction   `Scene::interaction` (its general, sphere and quadric forms: shape geometry,
                shading frame)
  emitter       emitter sampling and MIS densities (`Scene::sample_emitter*`, `emitter_pdf`,
                the emitters' and shapes' sampling under them, environment lookups, emitted
                radiance)
  BSDF          `SurfaceInteraction::bsdf_*`
  media         the medium calls of `volpath` (distance sampling, transmittance, phase)
  integrator    the integrator's own code (its loop, Russian roulette, MIS weights, the
                sampler's requests inlined into it) and callees not named above
  camera + film camera rays, the sampler's per-sample set-up and the film splat (the render
                loop outside the integrator); where the integrator is inlined into the
                loop (`path`, `volpath`: `Integrator::kind`), they count as "integrator"

With the efficiency ratio luz / Mitsuba `llvm_ad_rgb` of the committed bench
(`validation/report/summary.json`), it states what 2x needs: the speed-up over today's time
per sample (2 / ratio, at equal variance), and the bound on that speed-up if everything but
the ray queries (closest hits and shadow rays) cost nothing (1 / their share), which says
whether faster shading alone could get there. `--relabel` rewrites the table from the saved JSON
with the bench's current ratios, without profiling again (after a new `report.py` run).

The release binary's function boundaries are what the stages are read from; the bench times
the PGO build (`validation/pgo.py`), whose inlining differs, so shares are the release build's.
"""

import argparse
import json
import math
import re
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
LUZ = ROOT / "target" / "release" / "luz"

# Stage of a direct callee of the sampling loop or of the integrator, by function name.
STAGES = [
    # The scene's queries by their entry points: the general ones and the in-loop traversals
    # of sphere-only and cylinder/disk-only scenes, which `intersect`/`occluded` (inlined into
    # the integrator) pick between.
    ("closest hit", re.compile(r"luz_core::scene::Scene::intersect(_passable|_general|_spheres|_quadrics)?$")),
    ("shadow ray", re.compile(r"luz_core::scene::Scene::(un)?occluded(_general|_spheres|_quadrics)?$"
                              r"|luz_core::interaction::spawn_ray_between$")),
    ("interaction", re.compile(r"luz_core::scene::Scene::(interaction(_general)?|sphere_interaction"
                               r"|quadric_interaction)$")),
    # `sample_emitter*` is inlined into the integrator: its callees (the emitters', and through
    # `DiffuseSurface` the shapes' sampling) are then the integrator's.
    ("emitter", re.compile(r"luz_core::scene::Scene::(sample_emitter\w*|emitter_pdf|environment\w*|pick_emitter"
                           r"|emitter_sample_direction)$"
                           r"|SurfaceInteraction::emitted$|as luz_core::emitter::Emitter>::\w+$"
                           r"|as luz_core::shape::Shape>::(sample|pdf)_\w+$|DiffuseSurface::\w+$")),
    ("BSDF", re.compile(r"SurfaceInteraction::bsdf_\w+$|as luz_core::bsdf::Bsdf>::\w+$")),
    ("media", re.compile(r"luz_media|luz_core::medium|volpath::\w+$")),
]
COLUMNS = ["closest hit", "shadow ray", "interaction", "emitter", "BSDF", "media", "integrator",
           "camera + film"]
# `(callee) (calls)x` lines of callgrind_annotate's --tree=calling output.
CALLEE = re.compile(r"^\s*([\d,]+) \([\s\d.]+%\)\s+>\s+\S*?:(.+?) \((\d[\d,]*)x\)")
ENTRY = re.compile(r"^\s*([\d,]+) \([\s\d.]+%\)\s+\*\s+\S*?:(.+?)(?: \[.*\])?$")
SIZE = re.compile(r"(\d+)x(\d+) at (\d+) spp")


def num(s):
    return int(s.replace(",", ""))


def scenes(patterns):
    all_ = [p for p in sorted((ROOT / "scenes").rglob("*.xml"))
            if not p.parent.with_suffix(".xml").exists()]
    if patterns:
        all_ = [p for p in all_ if any(s in str(p) for s in patterns)]
    return all_


def film_size(scene, tmp):
    r = subprocess.run([str(LUZ), "render", str(scene), "--spp", "1", "-o", str(Path(tmp) / "size.exr"),
                        "-q", "--threads", "1"], capture_output=True, text=True, check=True)
    m = SIZE.search(r.stderr + r.stdout)
    if not m:
        raise SystemExit(f"profile.py: no film size in luz's output for {scene}")
    return int(m.group(1)), int(m.group(2))


def blocks(annotated):
    """callgrind_annotate --tree=calling output as {function: (inclusive, [(callee, cost, calls)])}."""
    out, cur = {}, None
    for line in annotated.splitlines():
        m = ENTRY.match(line)
        if m:
            cur = m.group(2).strip()
            out.setdefault(cur, (num(m.group(1)), []))
            continue
        m = CALLEE.match(line)
        if m and cur is not None:
            out[cur][1].append((m.group(2).strip(), num(m.group(1)), num(m.group(3))))
        elif not line.strip():
            cur = None
    return out


def stage_of(name):
    for stage, pat in STAGES:
        if pat.search(name):
            return stage
    return None


def profile(scene, samples_target, min_spp, tmp):
    w, h = film_size(scene, tmp)
    # At least one whole pass (`PASS_SPP` = 4 samples of each pixel): the tile's block set-up
    # and its addition to the film are paid once per pass, as in a render of many passes.
    spp = max(min_spp, math.ceil(samples_target / (w * h)))
    out = Path(tmp) / "cg.out"
    subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", str(LUZ), "render",
                    str(scene), "--spp", str(spp), "--threads", "1", "-o", str(Path(tmp) / "p.exr"), "-q"],
                   capture_output=True, check=True)
    ann = subprocess.run(["callgrind_annotate", "--tree=calling", "--inclusive=yes", str(out)],
                         capture_output=True, text=True, check=True).stdout
    b = blocks(ann)
    loop = [k for k in b if k.startswith("luz_render::renderer::render_passes::{{closure}}")]
    lis = [k for k in b if re.search(r"as luz_render::integrator::Integrator>::li$", k)]
    # `path` and `volpath` are inlined into the renderer's sample loop (`Integrator::kind`):
    # the loop is then the function that makes the closest-hit queries, and its own
    # instructions (the integrator's with the camera's and the film's) all count as
    # "integrator", "camera + film" keeping only what is outside it.
    hits = [k for k in b if any(stage_of(c) == "closest hit" for c, _, _ in b[k][1])]
    if not loop or not (lis or hits):
        raise SystemExit(f"profile.py: no sampling loop or integrator in the profile of {scene}")
    total = max(b[k][0] for k in loop)
    inlined = not lis
    li = max(lis or hits, key=lambda k: b[k][0])
    shares = dict.fromkeys(COLUMNS, 0)
    for callee, cost, _ in b[li][1]:
        shares[stage_of(callee) or "integrator"] += cost
    shares["integrator"] += b[li][0] - sum(c for _, c, _ in b[li][1])
    shares["camera + film"] = total - b[li][0]
    n = w * h * spp
    return {"scene": str(scene.relative_to(ROOT)), "size": f"{w}x{h}", "spp": spp,
            "per_sample": total / n, "shares": {k: v / total for k, v in shares.items()},
            "inlined": inlined}


def efficiencies():
    path = HERE / "report" / "summary.json"
    if not path.exists():
        return {}
    d = json.loads(path.read_text())
    return {s["scene"]: s.get("efficiency", {}).get("llvm_ad_rgb") for s in d["scenes"]}


def eff_value(e):
    """The bench's paired efficiency ratio (report.py --repeats) where it has one, else the
    schedule's."""
    if isinstance(e, dict):
        paired = e.get("paired")
        if isinstance(paired, dict) and isinstance(paired.get("efficiency"), (int, float)):
            return paired["efficiency"]
        for k in ("luz_over_mitsuba_median",):
            if isinstance(e.get(k), (int, float)):
                return e[k]
        return None
    return e if isinstance(e, (int, float)) else None


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scenes", nargs="*", help="only scenes whose path contains one of these")
    ap.add_argument("--samples", type=int, default=40000, help="samples per scene (spp rounded up)")
    ap.add_argument("--min-spp", type=int, default=4, help="fewest spp (default 4: one pass)")
    ap.add_argument("--out", type=Path, default=HERE / "report" / "profile.md")
    ap.add_argument("--relabel", action="store_true",
                    help="no profiling: rewrite the table from --out's JSON with the bench's current ratios")
    args = ap.parse_args(argv)
    effs = efficiencies()
    if args.relabel:
        rows = json.loads(args.out.with_suffix(".json").read_text())
        for r in rows:
            r["eff"] = eff_value(effs.get(r["scene"]))
    else:
        subprocess.run(["cargo", "build", "--release", "-q", "-p", "luz-cli"], cwd=ROOT, check=True)
        rows = []
        with tempfile.TemporaryDirectory() as tmp:
            for s in scenes(args.scenes):
                r = profile(s, args.samples, args.min_spp, tmp)
                r["eff"] = eff_value(effs.get(r["scene"]))
                rows.append(r)
                print(f"profile.py: {r['scene']}: {r['per_sample']:.0f} instructions per sample", flush=True)
    lines = [
        "# Where the time goes, per scene",
        "",
        "Generated by `validation/profile.py` (callgrind, release binary, one thread; method in its "
        "docstring). Instructions per sample of the render loop, and each stage's share of them. "
        "`eff` is the committed bench's efficiency ratio luz ÷ `llvm_ad_rgb` (its paired rounds' where it has them); `2× needs` the speed-up "
        "over today's time per sample that a ratio of 2 needs at equal variance (2 ÷ eff); `rays bound` "
        "the speed-up if everything but the ray queries cost nothing (1 ÷ their share). A `*` after "
        "the integrator's share: its `li` is inlined into the sample loop (`Integrator::kind`), so the "
        "camera's and the film's instructions are counted there.",
        "",
        "| scene | size × spp | instr/sample | " + " | ".join(COLUMNS) + " | eff | 2× needs | rays bound |",
        "|---" * (len(COLUMNS) + 6) + "|",
    ]
    for r in rows:
        sh = r["shares"]
        rays = sh["closest hit"] + sh["shadow ray"]
        eff = r["eff"]
        tail = f"{eff:.2f} | {2 / eff:.2f}×" if eff else "— | —"
        bound = f"{1 / rays:.1f}×" if rays > 0 else "—"
        lines.append(f"| {r['scene']} | {r['size']} × {r['spp']} | {r['per_sample']:.0f} | "
                     + " | ".join(f"{100 * sh[c]:.0f}%" + ("*" if c == "integrator" and r.get("inlined") else "")
                                  for c in COLUMNS) + f" | {tail} | {bound} |")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text("\n".join(lines) + "\n")
    (args.out.with_suffix(".json")).write_text(json.dumps(rows, indent=1) + "\n")
    print(f"profile.py: wrote {args.out}")


if __name__ == "__main__":
    sys.exit(main())
