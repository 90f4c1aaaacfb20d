<?xml version="1.0" encoding="utf-8"?>
<!--
  Stiff case: index-matched and very high indices of refraction. Four glass spheres:
    top     dielectric int_ior = ext_ior = 1.33 (eta exactly 1: no reflection, no bending, the
            sphere must vanish against the wall behind it), dielectric int_ior 1.000001 (eta - 1
            at the float32 resolution; Fresnel ~1e-13)
    bottom  dielectric int_ior 4 (F0 = 0.36, total internal reflection beyond 14.5 degrees, so
            light bounces inside many times), roughdielectric GGX alpha 0.3 int_ior 4
  Lighting as in near-mirror.xml: a small bright sphere light, a dim constant environment and
  an emissive checkerboard wall behind the spheres; no diffuse receivers (no caustic fireflies).
  max_depth 12 for the internal bounces of the high-index spheres.
-->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="96"/>

    <integrator type="path"><integer name="max_depth" value="12"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="30"/>
        <transform name="to_world">
            <lookat origin="0, 0, 6" target="0, 0, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="$res"/>
            <integer name="height" value="$res"/>
            <rfilter type="box"/>
            <string name="pixel_format" value="rgb"/>
        </film>
    </sensor>

    <emitter type="constant"><rgb name="radiance" value="0.15, 0.17, 0.2"/></emitter>
    <shape type="sphere">
        <point name="center" x="-1.5" y="2" z="2.5"/>
        <float name="radius" value="0.6"/>
        <emitter type="area"><rgb name="radiance" value="20, 18, 15"/></emitter>
    </shape>
    <!-- Emissive checkerboard wall behind the spheres, facing the camera. -->
    <shape type="rectangle">
        <transform name="to_world"><scale value="4"/><translate z="-2"/></transform>
        <emitter type="area">
            <texture type="checkerboard" name="radiance">
                <rgb name="color0" value="0.6, 0.55, 0.5"/>
                <rgb name="color1" value="0.05, 0.08, 0.15"/>
                <transform name="to_uv"><scale x="8" y="8"/></transform>
            </texture>
        </emitter>
    </shape>

    <!-- dielectric, int_ior = ext_ior = 1.33: index-matched, must be invisible -->
    <shape type="sphere">
        <point name="center" x="-0.75" y="0.75" z="0"/>
        <float name="radius" value="0.65"/>
        <bsdf type="dielectric"><float name="int_ior" value="1.33"/><float name="ext_ior" value="1.33"/></bsdf>
    </shape>
    <!-- dielectric, int_ior 1.000001: Fresnel reflectance ~1e-13, barely bends -->
    <shape type="sphere">
        <point name="center" x="0.75" y="0.75" z="0"/>
        <float name="radius" value="0.65"/>
        <bsdf type="dielectric"><float name="int_ior" value="1.000001"/></bsdf>
    </shape>
    <!-- dielectric, int_ior 4: F0 = 0.36, critical angle 14.5 degrees -->
    <shape type="sphere">
        <point name="center" x="-0.75" y="-0.75" z="0"/>
        <float name="radius" value="0.65"/>
        <bsdf type="dielectric"><float name="int_ior" value="4"/></bsdf>
    </shape>
    <!-- roughdielectric, GGX, alpha 0.3, int_ior 4 -->
    <shape type="sphere">
        <point name="center" x="0.75" y="-0.75" z="0"/>
        <float name="radius" value="0.65"/>
        <bsdf type="roughdielectric"><string name="distribution" value="ggx"/><float name="alpha" value="0.3"/><float name="int_ior" value="4"/></bsdf>
    </shape>
</scene>
