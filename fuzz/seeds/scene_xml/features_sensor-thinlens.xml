<?xml version="1.0" encoding="utf-8"?>
<!-- Depth of field: a thinlens camera (aperture_radius 0.12, focus_distance 4.5 along the
     optical axis) over a checkerboard floor with spheres at 2.5, 4.5 and 8 units; only the
     middle one is sharp. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="128"/>
    <integrator type="path">
        <integer name="max_depth" value="3"/>
    </integrator>
    <sensor type="thinlens">
        <float name="aperture_radius" value="0.12"/>
        <float name="focus_distance" value="4.5"/>
        <float name="fov" value="40"/>
        <transform name="to_world">
            <lookat origin="0, 1, 0" target="0, 0.75, -4.5" up="0, 1, 0"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="$res"/>
            <integer name="height" value="$res"/>
            <rfilter type="box"/>
            <string name="pixel_format" value="rgb"/>
        </film>
    </sensor>
    <shape type="rectangle">
        <transform name="to_world">
            <scale value="6"/>
            <rotate x="1" angle="-90"/>
            <translate z="-5"/>
        </transform>
        <bsdf type="diffuse">
            <texture type="checkerboard" name="reflectance">
                <rgb name="color0" value="0.05, 0.05, 0.05"/>
                <rgb name="color1" value="0.8, 0.8, 0.8"/>
                <transform name="to_uv"><scale value="12"/></transform>
            </texture>
        </bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" value="-0.55, 0.35, -2.5"/>
        <float name="radius" value="0.35"/>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.3, 0.2"/></bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" value="0.25, 0.5, -4.5"/>
        <float name="radius" value="0.5"/>
        <bsdf type="diffuse">
            <texture type="checkerboard" name="reflectance">
                <rgb name="color0" value="0.1, 0.6, 0.2"/>
                <rgb name="color1" value="0.9, 0.9, 0.9"/>
                <transform name="to_uv"><scale x="8" y="4"/></transform>
            </texture>
        </bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" value="1.2, 0.8, -8"/>
        <float name="radius" value="0.8"/>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.2, 0.4, 0.8"/></bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale value="1"/>
            <rotate x="1" angle="90"/>
            <translate x="1" y="4" z="-3"/>
        </transform>
        <emitter type="area"><rgb name="radiance" value="8, 7.5, 7"/></emitter>
    </shape>
    <emitter type="constant"><rgb name="radiance" value="0.2, 0.25, 0.3"/></emitter>
</scene>
