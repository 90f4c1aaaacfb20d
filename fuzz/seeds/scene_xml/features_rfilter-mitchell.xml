<?xml version="1.0" encoding="utf-8"?>
<!-- Sharp edges for a filter with negative lobes: a checkerboard floor, a sphere and a directly
     visible bright area light, reconstructed with $filter (mitchell by default; the lanczos and
     catmullrom references render the same file with -D filter=…). -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="128"/>
    <default name="filter" value="mitchell"/>
    <integrator type="path">
        <integer name="max_depth" value="3"/>
    </integrator>
    <sensor type="perspective">
        <float name="fov" value="45"/>
        <transform name="to_world">
            <lookat origin="0, 1.6, 4" target="0, 0.6, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="$res"/>
            <integer name="height" value="$res"/>
            <rfilter type="$filter"/>
            <string name="pixel_format" value="rgb"/>
        </film>
    </sensor>
    <shape type="rectangle">
        <transform name="to_world">
            <scale value="3"/>
            <rotate x="1" angle="-90"/>
        </transform>
        <bsdf type="diffuse">
            <texture type="checkerboard" name="reflectance">
                <rgb name="color0" value="0.05, 0.05, 0.05"/>
                <rgb name="color1" value="0.8, 0.8, 0.8"/>
                <transform name="to_uv"><scale value="6"/></transform>
            </texture>
        </bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" value="-0.4, 0.5, 0"/>
        <float name="radius" value="0.5"/>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.2, 0.4, 0.8"/></bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.3" y="0.6"/>
            <translate x="0.9" y="1.0" z="-0.5"/>
        </transform>
        <emitter type="area"><rgb name="radiance" value="20, 18, 15"/></emitter>
    </shape>
</scene>
