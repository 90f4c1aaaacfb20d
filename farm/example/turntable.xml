<?xml version="1.0" encoding="utf-8"?>
<!--
  A small turntable for the farm scripts: frame F views the scene from F degrees around the
  vertical axis (luz render -D frame=F). 96×72 pixels, a gaussian filter and a stratified
  sampler, so that parts must be summed, not averaged, and keep their sample sets.
-->
<scene version="3.0.0">
    <default name="frame" value="0"/>
    <default name="spp" value="64"/>

    <integrator type="path">
        <integer name="max_depth" value="6"/>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world">
            <lookat origin="0, 1.6, 4.5" target="0, 0.5, 0" up="0, 1, 0"/>
            <rotate y="1" angle="$frame"/>
        </transform>
        <sampler type="stratified">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="96"/>
            <integer name="height" value="72"/>
            <rfilter type="gaussian"/>
            <string name="pixel_format" value="rgb"/>
            <string name="component_format" value="float32"/>
        </film>
    </sensor>

    <shape type="rectangle">
        <transform name="to_world">
            <rotate x="1" angle="-90"/>
            <scale value="3"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.6, 0.6, 0.6"/>
        </bsdf>
    </shape>
    <shape type="cube">
        <transform name="to_world">
            <scale value="0.4"/>
            <rotate y="1" angle="30"/>
            <translate x="-0.7" y="0.4" z="0"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.2, 0.3, 0.7"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" value="0.6, 0.5, 0.2"/>
        <float name="radius" value="0.5"/>
        <bsdf type="roughconductor">
            <string name="material" value="Au"/>
            <float name="alpha" value="0.2"/>
        </bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale value="0.6"/>
            <rotate x="1" angle="90"/>
            <translate y="2.5"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="15, 14, 12"/>
        </emitter>
    </shape>
    <emitter type="constant">
        <rgb name="radiance" value="0.1, 0.12, 0.15"/>
    </emitter>
</scene>
