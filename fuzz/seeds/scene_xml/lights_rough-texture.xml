<?xml version="1.0" encoding="utf-8"?>
<!--
  Roughness textures (issue 7): rough conductors whose alpha varies over the surface.
    floor         roughconductor Al, GGX, alpha = checkerboard 0.02 / 0.4 (6×6 patches): the
                  smooth patches mirror the emissive checker wall, the rough ones blur it
    left sphere   roughconductor Au, Beckmann, alpha = bitmap roughness.png (8-bit grey,
                  sRGB-decoded: meridian stripes of about 0.02 and 0.4)
    right sphere  roughconductor Cu, GGX, anisotropic: alpha_u = the same bitmap read raw
                  (0.16 … 0.83), alpha_v = 0.05
    front sphere  roughdielectric (bk7/air), GGX, alpha = checkerboard 0.03 / 0.3 (4×4 per uv)
  Lit by a rectangular area light above and in front, the emissive checker wall behind and a
  dim constant environment. Reference: validation/reference.py at 1024 spp in 16 passes.
-->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="128"/>

    <integrator type="path"><integer name="max_depth" value="5"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="42"/>
        <transform name="to_world">
            <lookat origin="0, 1.6, 5" target="0, 0.4, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="$res"/>
            <integer name="height" value="$res"/>
            <rfilter type="box"/>
            <string name="pixel_format" value="rgb"/>
        </film>
    </sensor>

    <emitter type="constant"><rgb name="radiance" value="0.08, 0.09, 0.11"/></emitter>

    <shape type="rectangle">
        <transform name="to_world">
            <scale x="1.5" y="0.6"/>
            <rotate x="1" angle="110"/>
            <translate y="3.2" z="2.2"/>
        </transform>
        <emitter type="area"><rgb name="radiance" value="7, 6.5, 6"/></emitter>
    </shape>

    <!-- Emissive checker wall behind the scene, facing the camera. -->
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="3.5" y="1.8"/>
            <translate y="1.6" z="-2.5"/>
        </transform>
        <emitter type="area">
            <texture type="checkerboard" name="radiance">
                <rgb name="color0" value="1.0, 0.95, 0.85"/>
                <rgb name="color1" value="0.05, 0.08, 0.2"/>
                <transform name="to_uv"><scale x="7" y="4"/></transform>
            </texture>
        </emitter>
    </shape>

    <shape type="rectangle">
        <transform name="to_world">
            <scale value="3"/>
            <rotate x="1" angle="-90"/>
        </transform>
        <bsdf type="roughconductor">
            <string name="material" value="Al"/>
            <string name="distribution" value="ggx"/>
            <texture type="checkerboard" name="alpha">
                <float name="color0" value="0.02"/>
                <float name="color1" value="0.4"/>
                <transform name="to_uv"><scale x="3" y="3"/></transform>
            </texture>
        </bsdf>
    </shape>

    <shape type="sphere">
        <point name="center" x="-0.85" y="0.55" z="0.3"/>
        <float name="radius" value="0.55"/>
        <bsdf type="roughconductor">
            <string name="material" value="Au"/>
            <string name="distribution" value="beckmann"/>
            <texture type="bitmap" name="alpha">
                <string name="filename" value="lights/roughness.png"/>
            </texture>
        </bsdf>
    </shape>

    <shape type="sphere">
        <point name="center" x="0.85" y="0.55" z="0.3"/>
        <float name="radius" value="0.55"/>
        <bsdf type="roughconductor">
            <string name="material" value="Cu"/>
            <string name="distribution" value="ggx"/>
            <texture type="bitmap" name="alpha_u">
                <string name="filename" value="lights/roughness.png"/>
                <boolean name="raw" value="true"/>
            </texture>
            <float name="alpha_v" value="0.05"/>
        </bsdf>
    </shape>

    <shape type="sphere">
        <point name="center" x="0" y="0.35" z="1.4"/>
        <float name="radius" value="0.35"/>
        <bsdf type="roughdielectric">
            <string name="distribution" value="ggx"/>
            <texture type="checkerboard" name="alpha">
                <float name="color0" value="0.03"/>
                <float name="color1" value="0.3"/>
                <transform name="to_uv"><scale x="4" y="2"/></transform>
            </texture>
        </bsdf>
    </shape>
</scene>
