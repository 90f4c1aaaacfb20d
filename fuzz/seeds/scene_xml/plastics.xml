<?xml version="1.0" encoding="utf-8"?>
<!--
  Plastics and diffuse: smooth plastic (top row: default, nonlinear, water-index coating),
  rough plastic (middle: Beckmann 0.1, GGX 0.3, GGX 0.05 nonlinear) and Lambert (bottom:
  diffuse twice, twosided; luz's alias lambert is not in Mitsuba), in the conductors scene's setting. Checked against
  Mitsuba 3 by tests/all_scenes_vs_mitsuba.rs; reference by validation/reference.py at 512 spp
  in 8 passes (llvm_ad_rgb).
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

    <shape type="sphere">
        <point name="center" x="-1.6" y="1.0" z="0"/>
        <float name="radius" value="0.48"/>
        <bsdf type="plastic"><rgb name="diffuse_reflectance" value="0.7, 0.12, 0.1"/></bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="0" y="1.0" z="0"/>
        <float name="radius" value="0.48"/>
        <bsdf type="plastic"><rgb name="diffuse_reflectance" value="0.1, 0.5, 0.15"/><boolean name="nonlinear" value="true"/></bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="1.6" y="1.0" z="0"/>
        <float name="radius" value="0.48"/>
        <bsdf type="plastic"><rgb name="diffuse_reflectance" value="0.15, 0.2, 0.7"/><string name="int_ior" value="water"/></bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="-1.6" y="0" z="0"/>
        <float name="radius" value="0.48"/>
        <bsdf type="roughplastic"><rgb name="diffuse_reflectance" value="0.7, 0.12, 0.1"/><float name="alpha" value="0.1"/></bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="0" y="0" z="0"/>
        <float name="radius" value="0.48"/>
        <bsdf type="roughplastic"><string name="distribution" value="ggx"/><rgb name="diffuse_reflectance" value="0.1, 0.5, 0.15"/><float name="alpha" value="0.3"/></bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="1.6" y="0" z="0"/>
        <float name="radius" value="0.48"/>
        <bsdf type="roughplastic"><string name="distribution" value="ggx"/><rgb name="diffuse_reflectance" value="0.15, 0.2, 0.7"/><float name="alpha" value="0.05"/><boolean name="nonlinear" value="true"/></bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="-1.6" y="-1.0" z="0"/>
        <float name="radius" value="0.48"/>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.12, 0.1"/></bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="0" y="-1.0" z="0"/>
        <float name="radius" value="0.48"/>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.1, 0.5, 0.15"/></bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="1.6" y="-1.0" z="0"/>
        <float name="radius" value="0.48"/>
        <bsdf type="twosided"><bsdf type="diffuse"><rgb name="reflectance" value="0.15, 0.2, 0.7"/></bsdf></bsdf>
    </shape>
</scene>
