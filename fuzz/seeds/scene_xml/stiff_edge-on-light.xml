<?xml version="1.0" encoding="utf-8"?>
<!--
  Stiff case: a one-sided rectangular area light tilted 89.5 degrees, almost edge-on to the
  floor it lights and to the camera, so emitter sampling runs at cos(theta_light) of order 1e-2
  down to 0 (the solid-angle pdf r^2/|cos| becomes huge and must not turn into Inf/NaN), and a
  second light seen exactly edge-on (cos = 0 towards the camera axis). Diffuse floor and back wall.
-->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="96"/>

    <integrator type="path"><integer name="max_depth" value="5"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="50"/>
        <transform name="to_world">
            <lookat origin="0, 1.5, 4" target="0, 0.3, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="$res"/>
            <integer name="height" value="$res"/>
            <rfilter type="box"/>
            <string name="pixel_format" value="rgb"/>
        </film>
    </sensor>

    <bsdf type="diffuse" id="white"><rgb name="reflectance" value="0.75"/></bsdf>
    <shape type="rectangle">
        <transform name="to_world"><rotate x="1" angle="-90"/><scale value="4"/></transform>
        <ref id="white"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="4"/><translate z="-2"/></transform>
        <ref id="white"/>
    </shape>
    <!-- Facing the floor from 89.5 degrees: its normal points 0.5 degrees below the horizon. -->
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.8" y="0.3" z="1"/>
            <rotate x="1" angle="89.5"/>
            <translate x="-0.6" y="0.6" z="0"/>
        </transform>
        <emitter type="area"><rgb name="radiance" value="30, 24, 16"/></emitter>
    </shape>
    <!-- Exactly vertical, facing +x: edge-on to the camera's forward direction. -->
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.4" y="0.3" z="1"/>
            <rotate y="1" angle="90"/>
            <translate x="0.9" y="0.5" z="-0.5"/>
        </transform>
        <emitter type="area"><rgb name="radiance" value="6, 10, 20"/></emitter>
    </shape>
</scene>
