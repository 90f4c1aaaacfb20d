"""Tabulate Mitsuba 3's BSDF values at random direction pairs, for luz's BSDF unit comparison.

Usage:
    validation/.venv/bin/python validation/bsdf_tables.py [--pairs 200] [--seed 1]

Writes two files under validation/data/ (commit both):

bsdf-cases.tsv
    One case per line: `<id>\\t<bsdf XML element on one line>`. The element is plain Mitsuba 3
    XML without a version attribute, e.g.
    `roughconductor-ggx-au\\t<bsdf type="roughconductor"><string name="distribution" value="ggx"/>...</bsdf>`.
    Children may be <float>, <integer>, <boolean>, <string>, <rgb> (1 or 3 values),
    <spectrum> (one value) and nested <bsdf> elements (for wrappers such as twosided).

bsdf-tables.csv
    Header `case,kind,wi_x,wi_y,wi_z,wo_x,wo_y,wo_z,f_r,f_g,f_b,pdf,u1,u2_x,u2_y`, then rows of
    two kinds, all directions in the local shading frame (z = normal), written as f32 values
    with 9 significant digits (they read back to the exact f32 Mitsuba was given):

    eval    Mitsuba's `eval` and `pdf` for (wi, wo). f = eval / |cos θo|: luz's convention, the BSDF
            value without the cosine. u1, u2 are 0. Pairs with cos θo = 0 are not written.
            Mitsuba's `si.wi` is luz's `wi`.
    sample  Mitsuba's `sample(ctx, si, u1, (u2_x, u2_y))` at the given wi, written only when the
            sampled lobe is a delta lobe (or nothing was sampled), where the outcome is a
            deterministic function of u that any renderer must reproduce: wo is the sampled
            direction, f the sample weight (f·|cos θo|/pdf), pdf the sample's pdf (1 for a
            delta lobe chosen with certainty, the lobe probability otherwise); pdf = 0 and f = 0
            mean no sample, written only when that is certain too (a model with delta lobes
            only, or wi on a side the model does not respond on, per Mitsuba's FrontSide /
            BackSide flags). u1 picks the lobe as in Mitsuba (e.g. reflection when u1 < F for a
            smooth dielectric).

    Directions per case: a share where wo is Mitsuba's own BSDF sample (so glossy lobes get
    large values), uniform pairs on the upper hemisphere, grazing ones (cos down to 1e-4),
    pairs with wi or wo below the surface, and near-normal ones.

The Rust side is crates/luz-bsdfs/tests/mitsuba_tables.rs: it builds every case through
luz_bsdfs::create from the same XML and compares every row (relative tolerance ~1e-3 with an
absolute floor). To add a model: append (id, xml) entries to CASES below, rerun this script,
and the Rust test checks them with no further change (it fails for a model luz lacks).
"""

import argparse
import csv
import sys
from pathlib import Path

import numpy as np

from mitsuba_common import REPO_ROOT, mi, setup_variant

CASES = [
    # Lambert, and the two-sided wrapper (seen from below: mirrored directions).
    ("diffuse-default", '<bsdf type="diffuse"/>'),
    ("diffuse-rgb", '<bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.3, 0.05"/></bsdf>'),
    ("twosided-diffuse",
     '<bsdf type="twosided"><bsdf type="diffuse"><rgb name="reflectance" value="0.2, 0.6, 0.9"/></bsdf></bsdf>'),
    ("twosided-front-back",
     '<bsdf type="twosided"><bsdf type="diffuse"><float name="reflectance" value="0.3"/></bsdf>'
     '<bsdf type="roughconductor"><string name="material" value="Au"/></bsdf></bsdf>'),
    # Smooth conductors: delta reflection, compared through `sample` rows.
    ("conductor-default", '<bsdf type="conductor"/>'),
    ("conductor-au", '<bsdf type="conductor"><string name="material" value="Au"/></bsdf>'),
    ("conductor-cu-tinted",
     '<bsdf type="conductor"><string name="material" value="Cu"/>'
     '<rgb name="specular_reflectance" value="0.9, 0.5, 0.3"/></bsdf>'),
    ("conductor-eta-k",
     '<bsdf type="conductor"><rgb name="eta" value="0.2, 0.9, 1.1"/>'
     '<rgb name="k" value="3.9, 2.4, 2.1"/></bsdf>'),
    # Rough conductors: eval/pdf rows.
    ("roughconductor-default", '<bsdf type="roughconductor"/>'),
    ("roughconductor-ggx-au",
     '<bsdf type="roughconductor"><string name="distribution" value="ggx"/>'
     '<float name="alpha" value="0.3"/><string name="material" value="Au"/></bsdf>'),
    ("roughconductor-beckmann-cu",
     '<bsdf type="roughconductor"><string name="distribution" value="beckmann"/>'
     '<float name="alpha" value="0.2"/><string name="material" value="Cu"/></bsdf>'),
    ("roughconductor-ggx-al-aniso",
     '<bsdf type="roughconductor"><string name="distribution" value="ggx"/>'
     '<float name="alpha_u" value="0.05"/><float name="alpha_v" value="0.3"/>'
     '<string name="material" value="Al"/></bsdf>'),
    ("roughconductor-beckmann-ag-aniso",
     '<bsdf type="roughconductor"><string name="distribution" value="beckmann"/>'
     '<float name="alpha_u" value="0.4"/><float name="alpha_v" value="0.1"/>'
     '<string name="material" value="Ag"/></bsdf>'),
    ("roughconductor-ggx-au-allnormals",
     '<bsdf type="roughconductor"><string name="distribution" value="ggx"/>'
     '<float name="alpha" value="0.3"/><string name="material" value="Au"/>'
     '<boolean name="sample_visible" value="false"/></bsdf>'),
    ("roughconductor-beckmann-cu-allnormals",
     '<bsdf type="roughconductor"><float name="alpha" value="0.2"/>'
     '<string name="material" value="Cu"/><boolean name="sample_visible" value="false"/></bsdf>'),
    ("roughconductor-ggx-cr-aniso-allnormals",
     '<bsdf type="roughconductor"><string name="distribution" value="ggx"/>'
     '<float name="alpha_u" value="0.1"/><float name="alpha_v" value="0.5"/>'
     '<string name="material" value="Cr"/><boolean name="sample_visible" value="false"/></bsdf>'),
    ("roughconductor-beckmann-au-sharp",
     '<bsdf type="roughconductor"><float name="alpha" value="0.02"/>'
     '<string name="material" value="Au"/></bsdf>'),
    ("roughconductor-ggx-w-rough",
     '<bsdf type="roughconductor"><string name="distribution" value="ggx"/>'
     '<float name="alpha" value="1.0"/><string name="material" value="W"/></bsdf>'),
    ("roughconductor-ggx-eta-k-tinted",
     '<bsdf type="roughconductor"><string name="distribution" value="ggx"/>'
     '<float name="alpha" value="0.15"/><float name="eta" value="1.3"/>'
     '<float name="k" value="2.5"/><rgb name="specular_reflectance" value="0.7"/></bsdf>'),
    # Smooth plastic: diffuse eval/pdf rows, the mirror lobe through `sample` rows.
    ("plastic-default", '<bsdf type="plastic"/>'),
    ("plastic-rgb-nonlinear",
     '<bsdf type="plastic"><rgb name="diffuse_reflectance" value="0.9, 0.4, 0.05"/>'
     '<boolean name="nonlinear" value="true"/></bsdf>'),
    ("plastic-water-white",
     '<bsdf type="plastic"><string name="int_ior" value="water"/>'
     '<float name="diffuse_reflectance" value="1"/></bsdf>'),
    ("plastic-ior2-tinted",
     '<bsdf type="plastic"><float name="int_ior" value="2.0"/><float name="ext_ior" value="1.2"/>'
     '<rgb name="diffuse_reflectance" value="0.2, 0.5, 0.7"/>'
     '<rgb name="specular_reflectance" value="0.8, 0.6, 0.4"/></bsdf>'),
    ("plastic-black",
     '<bsdf type="plastic"><float name="diffuse_reflectance" value="0"/></bsdf>'),
    # Rough plastic: eval/pdf rows (glossy and diffuse lobes, tabulated coating transmittance).
    ("roughplastic-default", '<bsdf type="roughplastic"/>'),
    ("roughplastic-ggx-rgb-nonlinear",
     '<bsdf type="roughplastic"><string name="distribution" value="ggx"/>'
     '<float name="alpha" value="0.3"/><rgb name="diffuse_reflectance" value="0.9, 0.4, 0.05"/>'
     '<boolean name="nonlinear" value="true"/></bsdf>'),
    ("roughplastic-beckmann-sharp-ior2",
     '<bsdf type="roughplastic"><float name="alpha" value="0.02"/>'
     '<float name="int_ior" value="2.0"/><float name="diffuse_reflectance" value="1"/></bsdf>'),
    ("roughplastic-ggx-rough-water-allnormals",
     '<bsdf type="roughplastic"><string name="distribution" value="ggx"/>'
     '<float name="alpha" value="0.8"/><string name="int_ior" value="water"/>'
     '<boolean name="sample_visible" value="false"/>'
     '<rgb name="specular_reflectance" value="0.8, 0.6, 0.4"/></bsdf>'),
    ("roughplastic-beckmann-tinted-allnormals",
     '<bsdf type="roughplastic"><float name="alpha" value="0.2"/>'
     '<rgb name="diffuse_reflectance" value="0.2, 0.5, 0.7"/>'
     '<boolean name="sample_visible" value="false"/><float name="ext_ior" value="1.2"/></bsdf>'),
    ("roughplastic-ggx-alpha1-black",
     '<bsdf type="roughplastic"><string name="distribution" value="ggx"/>'
     '<float name="alpha" value="1"/><float name="diffuse_reflectance" value="0"/></bsdf>'),
    ("roughplastic-beckmann-denser-outside",
     '<bsdf type="roughplastic"><float name="alpha" value="0.3"/>'
     '<float name="int_ior" value="1.1"/><float name="ext_ior" value="1.5"/></bsdf>'),
    ("plastic-denser-outside",
     '<bsdf type="plastic"><float name="int_ior" value="1.1"/><float name="ext_ior" value="1.5"/></bsdf>'),
]

HEADER = ["case", "kind", "wi_x", "wi_y", "wi_z", "wo_x", "wo_y", "wo_z",
          "f_r", "f_g", "f_b", "pdf", "u1", "u2_x", "u2_y"]


def load_bsdf(xml):
    """Load a standalone <bsdf> element given without a version attribute."""
    tag_end = xml.index(" ", 1)
    return mi.load_string(xml[:tag_end] + ' version="3.0.0"' + xml[tag_end:])


def f32(v):
    return np.asarray(v, dtype=np.float32)


def unit(v):
    v = np.asarray(v, dtype=np.float64)
    return f32(v / np.linalg.norm(v))


def hemisphere(rng, z_range=(0.0, 1.0)):
    """A direction with cos θ uniform in z_range and uniform azimuth (z_range may be negative)."""
    z = rng.uniform(*z_range)
    phi = rng.uniform(0.0, 2.0 * np.pi)
    r = np.sqrt(max(0.0, 1.0 - z * z))
    return unit([r * np.cos(phi), r * np.sin(phi), z])


def interaction(wi):
    si = mi.SurfaceInteraction3f()
    si.p = mi.Point3f(0.0, 0.0, 0.0)
    si.n = mi.Normal3f(0.0, 0.0, 1.0)
    si.sh_frame = mi.Frame3f(mi.Vector3f(0.0, 0.0, 1.0))
    si.uv = mi.Point2f(0.5, 0.5)
    si.wi = mi.Vector3f(*[float(x) for x in wi])
    return si


def fmt(x):
    return "%.9g" % float(np.float32(x))


def direction_pairs(bsdf, rng, n):
    """(wi, wo) pairs of the kinds listed in the module docstring."""
    ctx = mi.BSDFContext()
    pairs = []
    kinds = ["sampled"] * 8 + ["uniform"] * 6 + ["grazing"] * 2 + ["below"] * 2 + ["normal"] * 2
    for i in range(n):
        kind = kinds[i % len(kinds)]
        if kind == "sampled":
            wi = hemisphere(rng, (0.02, 1.0))
            bs, _ = bsdf.sample(ctx, interaction(wi), float(rng.uniform()), mi.Point2f(*rng.uniform(size=2)))
            wo = unit(list(bs.wo)) if float(bs.pdf) > 0 and bs.wo[2] != 0 else hemisphere(rng)
        elif kind == "uniform":
            wi, wo = hemisphere(rng), hemisphere(rng)
        elif kind == "grazing":
            z = 10.0 ** rng.uniform(-4, -2)
            if i % 2:
                wi, wo = hemisphere(rng, (z, z)), hemisphere(rng)
            else:
                wi, wo = hemisphere(rng), hemisphere(rng, (z, z))
        elif kind == "below":
            if i % 2:
                wi, wo = hemisphere(rng, (-1.0, 0.0)), hemisphere(rng)
            else:
                wi, wo = hemisphere(rng), hemisphere(rng, (-1.0, 0.0))
        else:
            wi, wo = hemisphere(rng, (0.95, 1.0)), hemisphere(rng, (0.95, 1.0))
        if wo[2] != 0.0:
            pairs.append((wi, wo))
    return pairs


def rows_for(case_id, xml, rng, n_pairs):
    bsdf = load_bsdf(xml)
    ctx = mi.BSDFContext()
    rows = []
    for wi, wo in direction_pairs(bsdf, rng, n_pairs):
        si = interaction(wi)
        wo_m = mi.Vector3f(*[float(x) for x in wo])
        value = np.array(bsdf.eval(ctx, si, wo_m), dtype=np.float64).reshape(-1)
        if value.size == 1:
            value = np.repeat(value, 3)
        f = value / abs(float(wo[2]))
        pdf = float(bsdf.pdf(ctx, si, wo_m))
        rows.append([case_id, "eval", *map(fmt, wi), *map(fmt, wo), *map(fmt, f), fmt(pdf), "0", "0", "0"])
    # Deterministic samples: delta lobes, and no sample at all from a side the model ignores.
    flags = int(bsdf.flags())
    only_delta = not (flags & int(mi.BSDFFlags.Smooth))

    def unlit_side(wi):
        side = mi.BSDFFlags.FrontSide if wi[2] > 0 else mi.BSDFFlags.BackSide
        return not (flags & int(side))

    n_samples = max(1, n_pairs // 5)
    for i in range(n_samples):
        wi = hemisphere(rng, (-0.2, 1.0)) if i % 10 else hemisphere(rng, (1e-4, 1e-3))
        u1 = f32(rng.uniform())
        u2 = f32(rng.uniform(size=2))
        bs, weight = bsdf.sample(ctx, interaction(wi), float(u1), mi.Point2f(float(u2[0]), float(u2[1])))
        weight = np.array(weight, dtype=np.float64).reshape(-1)
        if weight.size == 1:
            weight = np.repeat(weight, 3)
        pdf = float(bs.pdf)
        delta = bool(int(bs.sampled_type) & int(mi.BSDFFlags.Delta))
        if pdf > 0 and not delta:
            continue
        if pdf <= 0 and not (only_delta or unlit_side(wi)):
            continue  # a failed glossy sample depends on how u is mapped: not comparable
        wo = list(bs.wo) if pdf > 0 else [0.0, 0.0, 0.0]
        if pdf <= 0:
            weight = np.zeros(3)
        rows.append([case_id, "sample", *map(fmt, wi), *map(fmt, wo), *map(fmt, weight), fmt(pdf),
                     fmt(u1), fmt(u2[0]), fmt(u2[1])])
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--pairs", type=int, default=200, help="eval rows per case (default 200)")
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args(argv)
    if not setup_variant("scalar_rgb"):
        raise SystemExit("bsdf_tables.py: Mitsuba's scalar_rgb variant is not available")
    mi.set_log_level(mi.LogLevel.Error)

    ids = [c[0] for c in CASES]
    if len(set(ids)) != len(ids):
        raise SystemExit("bsdf_tables.py: duplicate case ids")
    out_dir = REPO_ROOT / "validation" / "data"
    out_dir.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(args.seed)
    all_rows = []
    for case_id, xml in CASES:
        if "\t" in xml or "\n" in xml or "\t" in case_id or "," in case_id:
            raise SystemExit(f"bsdf_tables.py: case {case_id!r}: no tabs, newlines or commas")
        rows = rows_for(case_id, xml, rng, args.pairs)
        print(f"{case_id}: {sum(r[1] == 'eval' for r in rows)} eval rows, "
              f"{sum(r[1] == 'sample' for r in rows)} sample rows")
        all_rows.extend(rows)
    (out_dir / "bsdf-cases.tsv").write_text("".join(f"{i}\t{x}\n" for i, x in CASES))
    with open(out_dir / "bsdf-tables.csv", "w", newline="") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(HEADER)
        w.writerows(all_rows)
    print(f"wrote {out_dir / 'bsdf-cases.tsv'} ({len(CASES)} cases) and "
          f"{out_dir / 'bsdf-tables.csv'} ({len(all_rows)} rows), Mitsuba {mi.__version__}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
