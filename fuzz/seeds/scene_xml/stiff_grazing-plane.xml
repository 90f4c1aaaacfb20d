<?xml version="1.0" encoding="utf-8"?>
<!--
  Stiff case: a 2000 x 2000 diffuse ground plane seen from 0.05 units above it, the view
  running to the horizon, so most pixels hit the plane at grazing angles (cos theta down to
  ~1e-4 at the horizon), under a uniform sky and a low point light. A second
  large plane stands vertical far away, seen almost edge-on. Tests the shading frame, the
  ray-offset logic on huge primitives and the emitter/BSDF cosines at grazing incidence.
-->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="96"/>

    <integrator type="path"><integer name="max_depth" value="4"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="60"/>
        <transform name="to_world">
            <lookat origin="0, 0.05, 0" target="0, 0.02, -10" up="0, 1, 0"/>
        </transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="$res"/>
            <integer name="height" value="$res"/>
            <rfilter type="box"/>
            <string name="pixel_format" value="rgb"/>
        </film>
    </sensor>

    <shape type="rectangle">
        <transform name="to_world">
            <rotate x="1" angle="-90"/><scale value="1000"/>
        </transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.6, 0.5, 0.4"/></bsdf>
    </shape>
    <!-- A vertical wall, 400 units wide, turned -89 degrees (facing the camera side) so the camera sees it nearly edge-on. -->
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="200" y="3" z="1"/>
            <rotate y="1" angle="-89"/>
            <translate x="3" y="3" z="-150"/>
        </transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.3, 0.6, 0.8"/></bsdf>
    </shape>
    <emitter type="constant"><rgb name="radiance" value="0.8, 0.9, 1.0"/></emitter>
    <emitter type="point">
        <point name="position" x="-1" y="0.3" z="-3"/>
        <rgb name="intensity" value="2"/>
    </emitter>
</scene>
