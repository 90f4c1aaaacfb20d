<?xml version="1.0" encoding="utf-8"?>
<!--
  Conductors: gold, copper and aluminium (columns), each smooth (top row), rough GGX
  (middle, alpha 0.2) and rough Beckmann (bottom, alpha 0.3), on a grey diffuse floor, lit by
  a rectangular area light above and in front of them and by a constant environment.
  Checked against Mitsuba 3 by tests/conductors_vs_mitsuba.rs; the reference is made by
  validation/reference.py at 512 spp in 8 passes (llvm_ad_rgb).
-->
<scene version="3.0.0">
    <default name="spp" value="64"/>

    <integrator type="path">
        <integer name="max_depth" value="8"/>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="44"/>
        <string name="fov_axis" value="x"/>
        <transform name="to_world">
            <lookat origin="0, 0.6, 6" target="0, -0.05, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="160"/>
            <integer name="height" value="96"/>
            <rfilter type="gaussian"/>
            <string name="pixel_format" value="rgb"/>
            <string name="component_format" value="float32"/>
        </film>
    </sensor>

    <emitter type="constant">
        <rgb name="radiance" value="0.45, 0.5, 0.6"/>
    </emitter>

    <shape type="rectangle">
        <transform name="to_world">
            <scale x="1.5" y="0.8" z="1"/>
            <rotate x="1" angle="60"/>
            <translate x="0.5" y="3.2" z="3.0"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="9, 8.5, 8"/>
        </emitter>
    </shape>

    <shape type="rectangle">
        <transform name="to_world">
            <scale value="12"/>
            <rotate x="1" angle="-90"/>
            <translate y="-1.55" z="0"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.4, 0.4, 0.4"/>
        </bsdf>
    </shape>

    <!-- Top row: smooth. -->
    <shape type="sphere">
        <point name="center" x="-1.6" y="1.0" z="0"/>
        <float name="radius" value="0.48"/>
        <bsdf type="conductor">
            <string name="material" value="Au"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="0" y="1.0" z="0"/>
        <float name="radius" value="0.48"/>
        <bsdf type="conductor">
            <string name="material" value="Cu"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="1.6" y="1.0" z="0"/>
        <float name="radius" value="0.48"/>
        <bsdf type="conductor">
            <string name="material" value="Al"/>
        </bsdf>
    </shape>

    <!-- Middle row: GGX, alpha 0.2. -->
    <shape type="sphere">
        <point name="center" x="-1.6" y="0" z="0"/>
        <float name="radius" value="0.48"/>
        <bsdf type="roughconductor">
            <string name="material" value="Au"/>
            <string name="distribution" value="ggx"/>
            <float name="alpha" value="0.2"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="0" y="0" z="0"/>
        <float name="radius" value="0.48"/>
        <bsdf type="roughconductor">
            <string name="material" value="Cu"/>
            <string name="distribution" value="ggx"/>
            <float name="alpha" value="0.2"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="1.6" y="0" z="0"/>
        <float name="radius" value="0.48"/>
        <bsdf type="roughconductor">
            <string name="material" value="Al"/>
            <string name="distribution" value="ggx"/>
            <float name="alpha" value="0.2"/>
        </bsdf>
    </shape>

    <!-- Bottom row: Beckmann, alpha 0.3. -->
    <shape type="sphere">
        <point name="center" x="-1.6" y="-1.0" z="0"/>
        <float name="radius" value="0.48"/>
        <bsdf type="roughconductor">
            <string name="material" value="Au"/>
            <string name="distribution" value="beckmann"/>
            <float name="alpha" value="0.3"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="0" y="-1.0" z="0"/>
        <float name="radius" value="0.48"/>
        <bsdf type="roughconductor">
            <string name="material" value="Cu"/>
            <string name="distribution" value="beckmann"/>
            <float name="alpha" value="0.3"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="1.6" y="-1.0" z="0"/>
        <float name="radius" value="0.48"/>
        <bsdf type="roughconductor">
            <string name="material" value="Al"/>
            <string name="distribution" value="beckmann"/>
            <float name="alpha" value="0.3"/>
        </bsdf>
    </shape>
</scene>
