<?xml version="1.0" encoding="utf-8"?>
<!-- A floor and a sphere under two directional lights, one given by 'direction', one by 'to_world'. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <integrator type="path">
        <integer name="max_depth" value="3"/>
    </integrator>
    <sensor type="perspective">
        <float name="fov" value="45"/>
        <transform name="to_world">
            <lookat origin="0, 3.2, 4.2" target="0, 0.3, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="128"/>
            <integer name="height" value="128"/>
            <rfilter type="box"/>
            <string name="pixel_format" value="rgb"/>
        </film>
    </sensor>
    <shape type="rectangle">
        <transform name="to_world">
            <scale value="3"/>
            <rotate x="1" angle="-90"/>
        </transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.7, 0.7"/></bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" value="0, 0.6, 0"/>
        <float name="radius" value="0.6"/>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.5, 0.3"/></bsdf>
    </shape>
    <emitter type="directional">
        <vector name="direction" value="-1, -2, -0.5"/>
        <rgb name="irradiance" value="3, 2.5, 2"/>
    </emitter>
    <emitter type="directional">
        <rgb name="irradiance" value="0.3, 0.6, 1.2"/>
        <transform name="to_world">
            <lookat origin="0, 0, 0" target="1, -1.5, -1" up="0, 1, 0"/>
        </transform>
    </emitter>
</scene>
