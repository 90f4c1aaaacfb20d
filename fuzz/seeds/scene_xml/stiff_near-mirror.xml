<?xml version="1.0" encoding="utf-8"?>
<!--
  Stiff case: near-mirror microfacets. Four spheres, each with the roughness far below what
  microfacet models are usually used with, so D(m) peaks at 1/(pi alpha^2) ~ 3e7 (alpha 1e-4)
  and the lobes are nearly deltas that both light sampling and BSDF sampling must still find:
    top left      roughconductor, GGX, alpha 1e-4 (gold)
    top right     roughconductor, Beckmann, alpha 1e-4 (aluminium)
    bottom left   roughplastic, GGX, alpha 1e-3
    bottom right  roughdielectric, GGX, alpha 1e-3 (bk7)
  A small bright sphere light (radius 0.6, 3 units away, subtending ~0.2 rad) makes highlights a
  few pixels wide; a dim constant environment and an emissive checkerboard wall behind the
  spheres give the mirrors and the glass something to reflect and refract. There is no diffuse
  receiver besides the plastic's base, so no caustic fireflies blur the comparison.
-->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="96"/>

    <integrator type="path"><integer name="max_depth" value="8"/></integrator>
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

    <shape type="sphere">
        <point name="center" x="-0.75" y="0.75" z="0"/>
        <float name="radius" value="0.65"/>
        <bsdf type="roughconductor">
            <string name="material" value="Au"/>
            <string name="distribution" value="ggx"/>
            <float name="alpha" value="0.0001"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="0.75" y="0.75" z="0"/>
        <float name="radius" value="0.65"/>
        <bsdf type="roughconductor">
            <string name="material" value="Al"/>
            <string name="distribution" value="beckmann"/>
            <float name="alpha" value="0.0001"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="-0.75" y="-0.75" z="0"/>
        <float name="radius" value="0.65"/>
        <bsdf type="roughplastic">
            <string name="distribution" value="ggx"/>
            <float name="alpha" value="0.001"/>
            <rgb name="diffuse_reflectance" value="0.1, 0.3, 0.6"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="0.75" y="-0.75" z="0"/>
        <float name="radius" value="0.65"/>
        <bsdf type="roughdielectric">
            <string name="distribution" value="ggx"/>
            <float name="alpha" value="0.001"/>
        </bsdf>
    </shape>
</scene>
