<?xml version="1.0" encoding="utf-8"?>
<!--
  Stiff case: a small scene (floor, sphere, box, disk light, point light) translated by
  (ref_ox, ref_oy, ref_oz) = (2e4, -2e4, 2e4). Single-precision positions there have a spacing
  of about 2e-3, so ray offsets and hit points must scale with the coordinate magnitude: no
  acne, no black sphere, no light leaking under the box.

  Mitsuba 3 itself loses light here (its single-precision float32 renders at 2e4 come out
  10-35% darker than at the origin), so the reference is rendered with
  -D ref_ox=0 -D ref_oy=0 -D ref_oz=0: the same scene at the origin. Defines named ref_* are
  for the reference only (validation/README.md); luz renders this file at 2e4 and must match.
-->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="96"/>
    <default name="ref_ox" value="20000"/>
    <default name="ref_oy" value="-20000"/>
    <default name="ref_oz" value="20000"/>

    <integrator type="path"><integer name="max_depth" value="6"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="45"/>
        <transform name="to_world">
            <lookat origin="0, 1.2, 4.5" target="0, 0.3, 0" up="0, 1, 0"/>
            <translate x="$ref_ox" y="$ref_oy" z="$ref_oz"/>
        </transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="$res"/>
            <integer name="height" value="$res"/>
            <rfilter type="box"/>
            <string name="pixel_format" value="rgb"/>
        </film>
    </sensor>

    <bsdf type="diffuse" id="grey"><rgb name="reflectance" value="0.7"/></bsdf>

    <shape type="rectangle">
        <transform name="to_world">
            <rotate x="1" angle="-90"/><scale value="3"/>
            <translate x="$ref_ox" y="$ref_oy" z="$ref_oz"/>
        </transform>
        <ref id="grey"/>
    </shape>
    <shape type="sphere">
        <transform name="to_world">
            <scale value="0.5"/><translate y="0.5"/>
            <translate x="$ref_ox" y="$ref_oy" z="$ref_oz"/>
        </transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.3, 0.2"/></bsdf>
    </shape>
    <shape type="cube">
        <transform name="to_world">
            <scale value="0.4"/><rotate y="1" angle="30"/><translate x="0.9" y="0.4" z="0"/>
            <translate x="$ref_ox" y="$ref_oy" z="$ref_oz"/>
        </transform>
        <ref id="grey"/>
    </shape>
    <shape type="disk">
        <transform name="to_world">
            <rotate x="1" angle="90"/><scale value="0.6"/><translate x="0" y="2.5" z="0.5"/>
            <translate x="$ref_ox" y="$ref_oy" z="$ref_oz"/>
        </transform>
        <emitter type="area"><rgb name="radiance" value="12"/></emitter>
    </shape>
    <emitter type="point">
        <transform name="to_world">
            <translate x="2" y="2" z="2"/>
            <translate x="$ref_ox" y="$ref_oy" z="$ref_oz"/>
        </transform>
        <rgb name="intensity" value="1.5"/>
    </emitter>
</scene>
