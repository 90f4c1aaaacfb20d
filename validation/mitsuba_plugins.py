"""Mitsuba 3 versions of luz's classic reflection models, for rendering references.

Mitsuba 3 has no phong, blinn, ward or cooktorrance BSDF. This module defines them as Python
plugins with exactly the formulas, parameter names and defaults of luz's
crates/luz-bsdfs/src/{phong,blinn,ward,cooktorrance}.rs (see the doc blocks there for the
references), and registers them:

    import mitsuba as mi
    mi.set_variant("llvm_ad_rgb")       # or scalar_rgb; register() again after a variant change
    import mitsuba_plugins
    mitsuba_plugins.register()
    mi.load_dict({"type": "phong", "exponent": 100.0})

validation/reference.py and validation/time_mitsuba.py call register() after setting the
variant. All models use the local shading frame (z = normal) and are one-sided: zero unless
both si.wi and wo are above the surface. Mitsuba's conventions hold: eval() includes cos(theta_o),
sample() returns (BSDFSample3f, eval/pdf). The code is vectorized with Dr.Jit (dr.select and
masks, no Python branching on per-lane values), so it runs in scalar_rgb and llvm_ad_rgb alike.

Parameters (as in luz):
    phong         diffuse_reflectance (0.5), specular_reflectance (0.2), exponent (30)
    blinn         ... exponent (30), normalization ("exact" | "approximate")
    ward          ... variant ("ward" | "ward-duer" | "balanced"), alpha_u, alpha_v (0.1) or alpha
    cooktorrance  diffuse_reflectance (0.5), specular_reflectance = F0 (0.04), alpha (0.1)

mi.traverse() exposes the colours (textures) and the scalar parameters (exponent, alpha_u,
alpha_v, alpha); the scalar ones are plain Python floats in scalar_rgb, so updating them through
mi.traverse works in the JIT variants only.

Sampling: the specular lobe is chosen with probability lum(Ks)/(lum(Kd)+lum(Ks)) (for
cooktorrance Ks is Schlick's F at cos(theta_i)), and drawn close to its shape (cosine power
around the mirror direction; cos^n half vectors; Walter 2005 half vectors for Ward; Beckmann
half vectors); the pdf is the mixture of the cosine-weighted diffuse lobe and the specular one.
"""

import math

import drjit as dr
import mitsuba as mi
import numpy as np

NAMES = ("phong", "blinn", "ward", "cooktorrance")


def _pow(c, n):
    """c^n for c >= 0 as exp(n ln c), 0 where c <= 0 (also for n = 0: the lobe's support)."""
    return dr.select(c > 0, dr.exp(n * dr.log(dr.maximum(c, 1e-30))), 0.0)


def _unit(v):
    return dr.normalize(v)


def _define():
    """The plugin classes, for the active variant (mi.BSDF depends on it)."""

    def texture(props, name, default):
        return props.get_texture(name, default)

    def check_nonneg(tex, name):
        if tex.mean() < 0:
            raise ValueError(f"{name} must be non-negative")

    class Classic(mi.BSDF):
        """Shared parts: Kd/pi plus a specular lobe, two-lobe sampling, masks."""

        ks_default = 0.2

        def __init__(self, props):
            mi.BSDF.__init__(self, props)
            self.kd = texture(props, "diffuse_reflectance", 0.5)
            self.ks = texture(props, "specular_reflectance", self.ks_default)
            check_nonneg(self.kd, "diffuse_reflectance")
            check_nonneg(self.ks, "specular_reflectance")
            # Summed in single precision, as luz does (0.8 + 0.2 is exactly 1 there).
            total = float(np.float32(self.kd.max()) + np.float32(self.ks.max()))
            if total > 1.0:
                mi.Log(mi.LogLevel.Warn,
                       f"{self.name}: diffuse_reflectance + specular_reflectance reaches {total} > 1")
            diffuse = mi.BSDFFlags.DiffuseReflection | mi.BSDFFlags.FrontSide
            glossy = mi.BSDFFlags.GlossyReflection | mi.BSDFFlags.FrontSide
            self.m_components = [diffuse, glossy]
            self.m_flags = diffuse | glossy

        # To be provided by each model (unit wi, wo, both above the surface):
        #   spec(si, wi, wo, active) -> (f_spec Spectrum without cosine, pdf_spec Float)
        #   sample_spec(wi, u) -> (wo, valid)
        #   spec_weight(si, wi, active) -> Float (luminance-like weight of the specular lobe)

        def lobes(self, ctx):
            return (ctx.is_enabled(mi.BSDFFlags.DiffuseReflection, 0),
                    ctx.is_enabled(mi.BSDFFlags.GlossyReflection, 1))

        def spec_probability(self, ctx, si, wi, active):
            has_d, has_s = self.lobes(ctx)
            if not has_s:
                return mi.Float(0.0)
            if not has_d:
                return mi.Float(1.0)
            wd = dr.maximum(mi.luminance(self.kd.eval(si, active)), 0.0)
            ws = dr.maximum(self.spec_weight(si, wi, active), 0.0)
            return dr.select(wd + ws > 0, ws / dr.maximum(wd + ws, 1e-30), 0.0)

        def eval_pdf(self, ctx, si, wo, active=True):
            has_d, has_s = self.lobes(ctx)
            cos_i = mi.Frame3f.cos_theta(si.wi)
            cos_o = mi.Frame3f.cos_theta(wo)
            active = active & (cos_i > 0) & (cos_o > 0)
            wi_u, wo_u = _unit(si.wi), _unit(wo)
            f_spec, pdf_spec = self.spec(si, wi_u, wo_u, active)
            value = mi.Spectrum(0.0)
            if has_d:
                value += self.kd.eval(si, active) * dr.inv_pi
            if has_s:
                value += f_spec
            ps = self.spec_probability(ctx, si, wi_u, active)
            pdf = (1.0 - ps) * dr.maximum(wo_u.z, 0.0) * dr.inv_pi + ps * pdf_spec
            # Mitsuba's eval includes the cosine of the outgoing direction.
            return (dr.select(active, value * dr.maximum(wo_u.z, 0.0), 0.0),
                    dr.select(active, pdf, 0.0))

        def eval(self, ctx, si, wo, active=True):
            return self.eval_pdf(ctx, si, wo, active)[0]

        def pdf(self, ctx, si, wo, active=True):
            return self.eval_pdf(ctx, si, wo, active)[1]

        def sample(self, ctx, si, sample1, sample2, active=True):
            active = active & (mi.Frame3f.cos_theta(si.wi) > 0)
            wi_u = _unit(si.wi)
            ps = self.spec_probability(ctx, si, wi_u, active)
            choose_spec = sample1 < ps
            wo_s, valid_s = self.sample_spec(wi_u, sample2)
            wo_d = mi.warp.square_to_cosine_hemisphere(sample2)
            wo = dr.select(choose_spec, wo_s, wo_d)
            active = active & dr.select(choose_spec, valid_s, True) & (mi.Frame3f.cos_theta(wo) > 0)
            wo = _unit(wo)
            value, pdf = self.eval_pdf(ctx, si, wo, active)
            active = active & (pdf > 0)
            bs = dr.zeros(mi.BSDFSample3f)
            bs.wo = wo
            bs.pdf = dr.select(active, pdf, 0.0)
            bs.eta = 1.0
            bs.sampled_type = dr.select(choose_spec, mi.UInt32(+mi.BSDFFlags.GlossyReflection),
                                        mi.UInt32(+mi.BSDFFlags.DiffuseReflection))
            bs.sampled_component = dr.select(choose_spec, mi.UInt32(1), mi.UInt32(0))
            weight = dr.select(active, value / dr.maximum(pdf, 1e-30), 0.0)
            return (bs, weight)

        def traverse(self, callback):
            callback.put("diffuse_reflectance", self.kd, +mi.ParamFlags.Differentiable)
            callback.put("specular_reflectance", self.ks, +mi.ParamFlags.Differentiable)

        def parameters_changed(self, keys):
            pass

        def to_string(self):
            return f"{self.name}[kd={self.kd}, ks={self.ks}]"

    def reflect(wi, h):
        d = dr.dot(wi, h)
        return 2.0 * d * h - wi, d > 0

    class Phong(Classic):
        """f = Kd/pi + Ks (n+2)/(2 pi) max(0, R(wi).wo)^n (Lafortune & Willems 1994)."""
        name = "phong"

        def __init__(self, props):
            Classic.__init__(self, props)
            n = props.get("exponent", 30.0)
            if not n >= 0:
                raise ValueError(f"phong: exponent must be non-negative, got {n}")
            self.n = mi.Float(n)

        def lobe(self, wi, wo):
            r = mi.Vector3f(-wi.x, -wi.y, wi.z)
            d = 0.5 * dr.squared_norm(r - wo)  # 1 - r.wo, accurate near the peak
            return _pow(1.0 - d, self.n)

        def spec(self, si, wi, wo, active):
            c = self.lobe(wi, wo)
            f = self.ks.eval(si, active) * ((self.n + 2.0) * (0.5 * dr.inv_pi) * c)
            return f, (self.n + 1.0) * (0.5 * dr.inv_pi) * c

        def spec_weight(self, si, wi, active):
            return mi.luminance(self.ks.eval(si, active))

        def sample_spec(self, wi, u):
            r = mi.Vector3f(-wi.x, -wi.y, wi.z)
            # cos a = xi^(1/(n+1)), xi = 1 - u in (0, 1]
            cos_a = dr.exp(dr.log(1.0 - u.x) / (self.n + 1.0))
            sin_a = dr.safe_sqrt(1.0 - cos_a * cos_a)
            s, c = dr.sincos(dr.two_pi * u.y)
            local = mi.Vector3f(sin_a * c, sin_a * s, cos_a)
            return mi.Frame3f(r).to_world(local), mi.Bool(True)

        def traverse(self, callback):
            Classic.traverse(self, callback)
            callback.put("exponent", self.n, +mi.ParamFlags.NonDifferentiable)

    class Blinn(Classic):
        """f = Kd/pi + Ks (n+2)(n+4)/(8 pi (2^(-n/2)+n)) max(0, n.h)^n (or (n+8)/(8 pi))."""
        name = "blinn"

        def __init__(self, props):
            Classic.__init__(self, props)
            n = props.get("exponent", 30.0)
            if not n >= 0:
                raise ValueError(f"blinn: exponent must be non-negative, got {n}")
            self.normalization = props.get("normalization", "exact")
            if self.normalization not in ("exact", "approximate"):
                raise ValueError(f"blinn: normalization must be exact or approximate, got {self.normalization!r}")
            self.n = mi.Float(n)
            self.parameters_changed([])

        def parameters_changed(self, keys):
            n = self.n
            if self.normalization == "exact":
                self.norm = (n + 2.0) * (n + 4.0) / (8.0 * dr.pi * (dr.exp(-0.5 * math.log(2.0) * n) + n))
            else:
                self.norm = (n + 8.0) / (8.0 * dr.pi)

        def spec(self, si, wi, wo, active):
            h = wi + wo
            length = dr.norm(h)
            ok = (length > 0) & (h.z > 0)
            cos_h = h.z / dr.maximum(length, 1e-30)
            c = dr.select(ok, _pow(cos_h, self.n), 0.0)
            f = self.ks.eval(si, active) * (self.norm * c)
            # pdf_h / (4 wo.h), wo.h = |wi + wo| / 2
            pdf = (self.n + 1.0) * (0.5 * dr.inv_pi) * c / (2.0 * dr.maximum(length, 1e-30))
            return f, dr.select(ok, pdf, 0.0)

        def spec_weight(self, si, wi, active):
            return mi.luminance(self.ks.eval(si, active))

        def sample_spec(self, wi, u):
            cos_t = dr.exp(dr.log(1.0 - u.x) / (self.n + 1.0))
            sin_t = dr.safe_sqrt(1.0 - cos_t * cos_t)
            s, c = dr.sincos(dr.two_pi * u.y)
            return reflect(wi, mi.Vector3f(sin_t * c, sin_t * s, cos_t))

        def traverse(self, callback):
            Classic.traverse(self, callback)
            callback.put("exponent", self.n, +mi.ParamFlags.NonDifferentiable)

    class Ward(Classic):
        """f = Kd/pi + Ks e g, e = exp(-((h.x/au)^2 + (h.y/av)^2)/h.z^2), g per variant."""
        name = "ward"

        def __init__(self, props):
            Classic.__init__(self, props)
            self.variant = props.get("variant", "balanced")
            if self.variant not in ("ward", "ward-duer", "balanced"):
                raise ValueError(f"ward: variant must be ward, ward-duer or balanced, got {self.variant!r}")
            if props.has_property("alpha"):
                if props.has_property("alpha_u") or props.has_property("alpha_v"):
                    raise ValueError("ward: give either alpha or alpha_u and alpha_v, not both")
                au = av = props.get("alpha")
            else:
                au, av = props.get("alpha_u", 0.1), props.get("alpha_v", 0.1)
            if not (au > 0 and av > 0):
                raise ValueError("ward: alpha_u and alpha_v must be positive")
            self.au, self.av = mi.Float(au), mi.Float(av)

        def spec(self, si, wi, wo, active):
            h = wi + wo
            len2 = dr.squared_norm(h)
            ok = (len2 > 0) & (h.z > 0)
            hz = dr.maximum(h.z, 1e-30)
            x, y = h.x / self.au, h.y / self.av
            e = dr.exp(-(x * x + y * y) / (hz * hz))
            aa = self.au * self.av
            if self.variant == "ward":
                g = 1.0 / (4.0 * dr.pi * aa * dr.sqrt(dr.maximum(wi.z * wo.z, 1e-30)))
            elif self.variant == "ward-duer":
                g = 1.0 / (4.0 * dr.pi * aa * dr.maximum(wi.z * wo.z, 1e-30))
            else:
                g = len2 / (dr.pi * aa * (hz * hz) * (hz * hz))
            length = dr.sqrt(dr.maximum(len2, 1e-30))
            cos_h = hz / length
            # p_h = e / (pi au av cos^3), over 4 wo.h = 2 |H|
            pdf = e / (dr.pi * aa * cos_h * cos_h * cos_h) / (2.0 * length)
            f = self.ks.eval(si, active) * (e * g)
            return dr.select(ok, f, 0.0), dr.select(ok, pdf, 0.0)

        def spec_weight(self, si, wi, active):
            return mi.luminance(self.ks.eval(si, active))

        def sample_spec(self, wi, u):
            # Walter 2005, "Notes on the Ward BRDF"
            s, c = dr.sincos(dr.two_pi * u.y)
            x, y = self.au * c, self.av * s
            r = dr.sqrt(x * x + y * y)
            cos_p, sin_p = x / r, y / r
            a = dr.square(cos_p / self.au) + dr.square(sin_p / self.av)
            tan2 = -dr.log(1.0 - u.x) / a
            cos_t = dr.rsqrt(1.0 + tan2)
            sin_t = dr.sqrt(tan2) * cos_t
            return reflect(wi, mi.Vector3f(sin_t * cos_p, sin_t * sin_p, cos_t))

        def traverse(self, callback):
            Classic.traverse(self, callback)
            callback.put("alpha_u", self.au, +mi.ParamFlags.NonDifferentiable)
            callback.put("alpha_v", self.av, +mi.ParamFlags.NonDifferentiable)

    class CookTorrance(Classic):
        """f = Kd/pi + D G F / (4 cos_i cos_o): Beckmann D, V-cavity G, Schlick F (F0 = Ks)."""
        name = "cooktorrance"
        ks_default = 0.04

        def __init__(self, props):
            Classic.__init__(self, props)
            if float(self.ks.max()) > 1.0:
                raise ValueError("cooktorrance: specular_reflectance (F0) must be at most 1")
            a = props.get("alpha", 0.1)
            if not a > 0:
                raise ValueError(f"cooktorrance: alpha must be positive, got {a}")
            self.alpha = mi.Float(a)

        @staticmethod
        def schlick(f0, cos):
            m = dr.clip(1.0 - cos, 0.0, 1.0)
            m2 = m * m
            return f0 + (1.0 - f0) * (m2 * m2 * m)

        def spec(self, si, wi, wo, active):
            hv = wi + wo
            length = dr.norm(hv)
            ok = (length > 0) & (hv.z > 0)
            hz = dr.maximum(hv.z, 1e-30)
            a2 = self.alpha * self.alpha
            tan2 = (hv.x * hv.x + hv.y * hv.y) / (hz * hz)
            cos_h = hz / dr.maximum(length, 1e-30)
            c2 = cos_h * cos_h
            d = dr.exp(-tan2 / a2) / (dr.pi * a2 * c2 * c2)
            dot_h = 0.5 * length  # wi.h = wo.h
            g = dr.minimum(dr.minimum(2.0 * cos_h * wo.z / dot_h, 2.0 * cos_h * wi.z / dot_h), 1.0)
            fres = self.schlick(self.ks.eval(si, active), dot_h)
            f = fres * (d * g / (4.0 * wi.z * wo.z))
            pdf = d * cos_h / (4.0 * dot_h)
            return dr.select(ok, f, 0.0), dr.select(ok, pdf, 0.0)

        def spec_weight(self, si, wi, active):
            return mi.luminance(self.schlick(self.ks.eval(si, active), wi.z))

        def sample_spec(self, wi, u):
            tan2 = -self.alpha * self.alpha * dr.log(1.0 - u.x)
            cos_t = dr.rsqrt(1.0 + tan2)
            sin_t = dr.sqrt(tan2) * cos_t
            s, c = dr.sincos(dr.two_pi * u.y)
            return reflect(wi, mi.Vector3f(sin_t * c, sin_t * s, cos_t))

        def traverse(self, callback):
            Classic.traverse(self, callback)
            callback.put("alpha", self.alpha, +mi.ParamFlags.NonDifferentiable)

    return {"phong": Phong, "blinn": Blinn, "ward": Ward, "cooktorrance": CookTorrance}


def register():
    """Register phong, blinn, ward and cooktorrance with the active Mitsuba variant."""
    if mi.variant() is None:
        raise RuntimeError("mitsuba_plugins.register(): set a Mitsuba variant first")
    for name, cls in _define().items():
        mi.register_bsdf(name, lambda props, cls=cls: cls(props))
