<?xml version="1.0" encoding="utf-8"?>
<!--
  Stiff case: fully rough and extremely anisotropic microfacets. Six spheres:
    top     roughconductor GGX alpha 1 (Cu), roughconductor Beckmann alpha 1 (Au),
            roughplastic GGX alpha 1
    bottom  roughplastic Beckmann alpha 1, roughconductor GGX alpha_u 0.01 / alpha_v 1 (Al),
            roughconductor Beckmann alpha_u 1 / alpha_v 0.01 (Ag)
  At alpha 1 the distributions have their widest support (Beckmann's tails reach the horizon,
  GGX's heavy tails put most mass at grazing normals), the shadowing terms are far from 1 and the
  visible-normal samplers work at their extreme; the anisotropic ones have a 100:1 aspect ratio.
  The spheres' poles point up (+y), so the tangent dp/du runs along the parallels, as in Mitsuba.
  A rectangular area light in front, a dim constant environment and a diffuse checkerboard floor.
-->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="96"/>

    <integrator type="path"><integer name="max_depth" value="6"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="38"/>
        <transform name="to_world">
            <lookat origin="0, 0.4, 6" target="0, 0, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="$res"/>
            <integer name="height" value="$res"/>
            <rfilter type="box"/>
            <string name="pixel_format" value="rgb"/>
        </film>
    </sensor>

    <emitter type="constant"><rgb name="radiance" value="0.1, 0.11, 0.13"/></emitter>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="1" y="0.6" z="1"/>
            <lookat origin="-2, 3, 4" target="0, 0, 0" up="0, 1, 0"/>
        </transform>
        <emitter type="area"><rgb name="radiance" value="12, 11, 10"/></emitter>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="6"/><rotate x="1" angle="-90"/><translate y="-1.05"/></transform>
        <bsdf type="diffuse">
            <texture type="checkerboard" name="reflectance">
                <rgb name="color0" value="0.6"/>
                <rgb name="color1" value="0.25"/>
                <transform name="to_uv"><scale x="12" y="12"/></transform>
            </texture>
        </bsdf>
    </shape>

    <!-- roughconductor, GGX, alpha 1 (copper) -->
    <shape type="sphere">
        <transform name="to_world">
            <scale value="0.48"/><rotate x="1" angle="-90"/><translate x="-1.1" y="0.55" z="0"/>
        </transform>
        <bsdf type="roughconductor"><string name="material" value="Cu"/><string name="distribution" value="ggx"/><float name="alpha" value="1"/></bsdf>
    </shape>
    <!-- roughconductor, Beckmann, alpha 1 (gold) -->
    <shape type="sphere">
        <transform name="to_world">
            <scale value="0.48"/><rotate x="1" angle="-90"/><translate x="0.0" y="0.55" z="0"/>
        </transform>
        <bsdf type="roughconductor"><string name="material" value="Au"/><string name="distribution" value="beckmann"/><float name="alpha" value="1"/></bsdf>
    </shape>
    <!-- roughplastic, GGX, alpha 1 -->
    <shape type="sphere">
        <transform name="to_world">
            <scale value="0.48"/><rotate x="1" angle="-90"/><translate x="1.1" y="0.55" z="0"/>
        </transform>
        <bsdf type="roughplastic"><string name="distribution" value="ggx"/><float name="alpha" value="1"/><rgb name="diffuse_reflectance" value="0.6, 0.15, 0.1"/></bsdf>
    </shape>
    <!-- roughplastic, Beckmann, alpha 1 -->
    <shape type="sphere">
        <transform name="to_world">
            <scale value="0.48"/><rotate x="1" angle="-90"/><translate x="-1.1" y="-0.55" z="0"/>
        </transform>
        <bsdf type="roughplastic"><string name="distribution" value="beckmann"/><float name="alpha" value="1"/><rgb name="diffuse_reflectance" value="0.1, 0.4, 0.2"/></bsdf>
    </shape>
    <!-- roughconductor, GGX, alpha_u 0.01, alpha_v 1 (aluminium) -->
    <shape type="sphere">
        <transform name="to_world">
            <scale value="0.48"/><rotate x="1" angle="-90"/><translate x="0.0" y="-0.55" z="0"/>
        </transform>
        <bsdf type="roughconductor"><string name="material" value="Al"/><string name="distribution" value="ggx"/><float name="alpha_u" value="0.01"/><float name="alpha_v" value="1"/></bsdf>
    </shape>
    <!-- roughconductor, Beckmann, alpha_u 1, alpha_v 0.01 (silver) -->
    <shape type="sphere">
        <transform name="to_world">
            <scale value="0.48"/><rotate x="1" angle="-90"/><translate x="1.1" y="-0.55" z="0"/>
        </transform>
        <bsdf type="roughconductor"><string name="material" value="Ag"/><string name="distribution" value="beckmann"/><float name="alpha_u" value="1"/><float name="alpha_v" value="0.01"/></bsdf>
    </shape>
</scene>
