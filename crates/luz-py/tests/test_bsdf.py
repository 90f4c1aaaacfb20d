"""BSDF queries from Python against the Rust values, for every registered model, and the
numbers of `luz bsdf`."""

import re

import numpy as np
import pytest

import luz
from conftest import run

# Models that need parameters or nested BSDFs to be built; every other registered name is
# tested as `<bsdf type="NAME"/>` (its defaults). A new model that cannot be built that way
# fails `test_every_registered_bsdf_is_covered` until it gets a line here.
CASES = {
    "twosided": '<bsdf type="twosided"><bsdf type="roughconductor"><float name="alpha" value="0.3"/></bsdf></bsdf>',
    "blendbsdf": '<bsdf type="blendbsdf"><float name="weight" value="0.3"/><bsdf type="diffuse"/><bsdf type="roughplastic"/></bsdf>',
    "mask": '<bsdf type="mask"><float name="opacity" value="0.4"/><bsdf type="diffuse"/></bsdf>',
    "normalmap": '<bsdf type="normalmap"><rgb name="normalmap" value="0.65, 0.25, 0.9"/><bsdf type="roughconductor"><float name="alpha" value="0.2"/></bsdf></bsdf>',
    "ward": '<bsdf type="ward"><string name="variant" value="ward-duer"/><float name="alpha_u" value="0.1"/><float name="alpha_v" value="0.4"/></bsdf>',
    "roughdielectric": '<bsdf type="roughdielectric"><float name="alpha" value="0.2"/><float name="int_ior" value="1.5"/></bsdf>',
}


def xml_of(name):
    return CASES.get(name, f'<bsdf type="{name}"/>')


def test_every_registered_bsdf_is_covered():
    names = luz.bsdf_names()
    assert len(names) >= 18 and "diffuse" in names and "ward" in names
    for name in names:
        b = luz.load_bsdf(xml_of(name))
        assert isinstance(b, luz.Bsdf)


def rust_values(bin_path, xml, n, seed):
    """The Rust reference (crates/luz-validate/examples/bsdf_values.rs) as an (n, 23) float32
    array."""
    out = run([bin_path, xml, n, seed]).stdout.split()
    words = np.array([int(w, 16) for w in out], dtype=np.uint32).reshape(n, 23)
    return words.view(np.float32), words


@pytest.mark.parametrize("name", luz.bsdf_names())
def test_eval_pdf_sample_equal_the_rust_values(name, bsdf_values_bin):
    n = 3000
    xml = xml_of(name)
    v, bits = rust_values(bsdf_values_bin, xml, n, 11)
    wi, wo, u1, u2 = v[:, 0:3], v[:, 3:6], v[:, 6], v[:, 7:9]
    b = luz.load_bsdf(xml)

    def same(a, ref):
        a = np.ascontiguousarray(a, dtype=np.float32)
        return np.array_equal(a.view(np.uint32), np.ascontiguousarray(ref).view(np.uint32))

    f = b.eval(wi, wo)
    assert f.shape == (n, 3) and f.dtype == np.float32
    assert same(f, v[:, 9:12]), f"{name}: eval differs"
    p = b.pdf(wi, wo)
    assert p.shape == (n,) and same(p, v[:, 12]), f"{name}: pdf differs"
    s = b.sample(wi, u1, u2)
    valid = v[:, 13] == 1.0
    assert np.array_equal(s.valid, valid), f"{name}: which draws give a sample differs"
    assert same(s.wo[valid], v[valid, 14:17]), f"{name}: sampled wo differs"
    assert same(s.weight[valid], v[valid, 17:20]), f"{name}: sample weight differs"
    assert same(s.pdf[valid], v[valid, 20]) and same(s.eta[valid], v[valid, 21])
    assert np.array_equal(s.lobe[valid], bits[valid, 22]), f"{name}: sampled lobe differs"
    assert s.lobe.dtype == np.uint32
    # The flags of the sampled lobes are lobes the model claims.
    assert np.all((s.lobe & ~np.uint32(b.flag_bits)) == 0)
    # One wi for every row: the same as repeating it.
    f0 = b.eval(wi[0], wo[:50])
    assert np.array_equal(f0, b.eval(np.repeat(wi[:1], 50, axis=0), wo[:50]))


PHONG = (
    '<bsdf type="phong"><float name="exponent" value="20"/>'
    '<rgb name="diffuse_reflectance" value="0.1, 0.2, 0.3"/>'
    '<rgb name="specular_reflectance" value="0.6, 0.5, 0.4"/></bsdf>'
)


def cli_albedo(luz_bin, xml, samples):
    """The albedo table `luz bsdf` prints: θi → (mean[3], stderr[3])."""
    out = run([luz_bin, "bsdf", xml, "--samples", samples]).stdout
    rows = {}
    num = r"([0-9.]+)"
    for line in out.splitlines():
        m = re.match(rf"\s+{num}\s+{num} ± {num}\s+{num} ± {num}\s+{num} ± {num}$", line)
        if m:
            x = [float(g) for g in m.groups()]
            rows[x[0]] = (np.array(x[1::2]), np.array(x[2::2]))
    return rows, out


def test_phong_energy_table_from_eval_matches_luz_bsdf(luz_bin):
    """∫ f |cos θo| dωo by midpoint quadrature of `eval` in NumPy, against the Monte Carlo
    albedo of `luz bsdf` (100 000 samples per θi): within 4 standard errors plus 1e-4 for the
    quadrature."""
    rows, out = cli_albedo(luz_bin, PHONG, 100_000)
    assert len(rows) == 12, out
    b = luz.load_bsdf(PHONG)
    nmu, nphi = 1000, 2000
    mu = (np.arange(nmu) + 0.5) / nmu  # cos θo
    phi = (np.arange(nphi) + 0.5) / nphi * 2 * np.pi
    m, p = np.meshgrid(mu, phi, indexing="ij")
    s = np.sqrt(1 - m * m)
    wo = np.stack([s * np.cos(p), s * np.sin(p), m], axis=-1).reshape(-1, 3)
    dw = (1.0 / nmu) * (2 * np.pi / nphi)
    for theta, (mean, err) in sorted(rows.items()):
        t = np.radians(theta)
        wi = np.array([np.sin(t), 0.0, np.cos(t)])
        f = b.eval(wi, wo).astype(np.float64)
        quad = (f * wo[:, 2:3]).sum(axis=0) * dw
        assert np.all(np.abs(quad - mean) <= 4 * err + 1e-4), (theta, quad, mean, err)
    # The binding's own albedo is the CLI's table (same seeds), to the printed digits.
    mean, err = b.albedo(None, samples=100_000, seed=0)
    assert mean.shape == (12, 3)
    for k, theta in enumerate(sorted(rows)):
        assert np.all(np.abs(mean[k] - rows[theta][0]) <= 5e-6)
        assert np.all(np.abs(err[k] - rows[theta][1]) <= 5e-6)
    one, one_err = b.albedo(30.0, samples=100_000, seed=3)
    assert one.shape == (3,) and np.array_equal(one, mean[3])


def test_checks_return_the_numbers_luz_bsdf_prints(luz_bin):
    xml = xml_of("roughdielectric")
    out = run([luz_bin, "bsdf", xml, "--samples", 2000]).stdout
    b = luz.load_bsdf(xml)
    r = b.check(samples=2000)
    assert r["flags"] == b.flags
    printed = [float(x) for x in re.findall(r"chi2: θi = +[0-9.]+°: p = ([0-9.]+)", out)]
    assert len(printed) == len(r["chi2"]) == 5
    for c, p in zip(r["chi2"], printed):
        assert abs(c["p_value"] - p) <= 5e-5 and c["dof"] > 0
    worst = float(re.search(r"reciprocity: max relative .* = ([0-9.e+-]+) over", out).group(1))
    assert abs(r["reciprocity"]["worst"] - worst) <= 1e-3 * max(worst, 1e-30)
    assert r["scan"]["failures"] == 0
    assert r["albedo"]["mean"].shape == (12, 3)
    single = b.chi2(45.0, seed=1)  # the second angle of the report, seed + 1
    assert single["p_value"] == r["chi2"][1]["p_value"] and single["theta_i"] == 45.0
    assert 0.9 < single["pdf_integral"] <= 1.0001


def test_eval_has_no_cosine():
    """Lambert: f = ρ/π whatever the angle (Mitsuba's eval would return ρ/π·cos θo)."""
    b = luz.load_bsdf('<bsdf type="diffuse"><float name="reflectance" value="0.5"/></bsdf>')
    t = np.radians([0.0, 40.0, 80.0])
    wo = np.stack([np.sin(t), np.zeros(3), np.cos(t)], axis=-1)
    f = b.eval([0, 0, 1], wo)
    assert np.allclose(f, 0.5 / np.pi, rtol=1e-6)
    assert np.allclose(b.pdf([0, 0, 1], wo), np.cos(t) / np.pi, rtol=1e-5)
