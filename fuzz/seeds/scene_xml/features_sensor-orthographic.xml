<?xml version="1.0" encoding="utf-8"?>
<!-- An orthographic view: to_world scales the view (2.6 × the [-1, 1]² film square) and aims it
     with a lookat; near_clip/far_clip cut the floor's far corner (the clip range is measured in
     world units along the view, as in Mitsuba). A sphere, a rotated cube, a floor and an area
     light with a dim constant fill. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="128"/>
    <integrator type="path">
        <integer name="max_depth" value="4"/>
    </integrator>
    <sensor type="orthographic">
        <float name="near_clip" value="1"/>
        <float name="far_clip" value="7.2"/>
        <transform name="to_world">
            <scale x="2.6" y="2.6" z="1"/>
            <lookat origin="3, 3.2, 3" target="0, 0.4, 0" up="0, 1, 0"/>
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
            <scale value="2.5"/>
            <rotate x="1" angle="-90"/>
        </transform>
        <bsdf type="diffuse">
            <texture type="checkerboard" name="reflectance">
                <rgb name="color0" value="0.15, 0.15, 0.15"/>
                <rgb name="color1" value="0.7, 0.7, 0.7"/>
                <transform name="to_uv"><scale value="5"/></transform>
            </texture>
        </bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" value="0.6, 0.5, -0.4"/>
        <float name="radius" value="0.5"/>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.4, 0.2"/></bsdf>
    </shape>
    <shape type="cube">
        <transform name="to_world">
            <scale value="0.35"/>
            <rotate y="1" angle="30"/>
            <translate x="-0.7" y="0.35" z="0.6"/>
        </transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.2, 0.5, 0.8"/></bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale value="0.6"/>
            <rotate x="1" angle="90"/>
            <translate x="-0.5" y="3" z="-0.5"/>
        </transform>
        <emitter type="area"><rgb name="radiance" value="12, 11, 9"/></emitter>
    </shape>
    <emitter type="constant"><rgb name="radiance" value="0.15"/></emitter>
</scene>
