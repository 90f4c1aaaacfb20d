<?xml version="1.0" encoding="utf-8"?>
<!-- Instancing: a shapegroup (a smooth OBJ sphere with a plastic BSDF and a small cube) placed
     four times by instances with translations, rotations and a non-uniform scale (which also
     transforms the shading normals), over a floor, lit by an area light and a dim sky. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="128"/>
    <integrator type="path">
        <integer name="max_depth" value="4"/>
    </integrator>
    <sensor type="perspective">
        <float name="fov" value="45"/>
        <transform name="to_world">
            <lookat origin="0, 2.4, 5" target="0, 0.4, 0" up="0, 1, 0"/>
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
    <shape type="shapegroup" id="ornament">
        <shape type="obj">
            <string name="filename" value="features/../meshes/sphere_smooth.obj"/>
            <transform name="to_world">
                <scale value="0.45"/>
                <translate y="0.45"/>
            </transform>
            <bsdf type="plastic">
                <rgb name="diffuse_reflectance" value="0.7, 0.25, 0.1"/>
            </bsdf>
        </shape>
        <shape type="cube">
            <transform name="to_world">
                <scale value="0.15"/>
                <translate x="0.55" y="0.15" z="0.3"/>
            </transform>
            <bsdf type="diffuse"><rgb name="reflectance" value="0.2, 0.5, 0.8"/></bsdf>
        </shape>
    </shape>
    <shape type="instance">
        <ref id="ornament"/>
    </shape>
    <shape type="instance">
        <ref id="ornament"/>
        <transform name="to_world">
            <rotate y="1" angle="120"/>
            <translate x="-1.5" z="-0.6"/>
        </transform>
    </shape>
    <shape type="instance">
        <ref id="ornament"/>
        <transform name="to_world">
            <scale x="1.5" y="0.6" z="1"/>
            <rotate y="1" angle="-35"/>
            <translate x="1.5" z="-0.4"/>
        </transform>
    </shape>
    <shape type="instance">
        <ref id="ornament"/>
        <transform name="to_world">
            <scale value="0.6"/>
            <rotate x="1" angle="25"/>
            <translate x="0.2" y="0.1" z="1.4"/>
        </transform>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale value="4"/>
            <rotate x="1" angle="-90"/>
        </transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.6, 0.6, 0.6"/></bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale value="0.8"/>
            <rotate x="1" angle="90"/>
            <translate x="-0.8" y="3.5" z="1.5"/>
        </transform>
        <emitter type="area"><rgb name="radiance" value="10, 9.5, 9"/></emitter>
    </shape>
    <emitter type="constant"><rgb name="radiance" value="0.1, 0.12, 0.15"/></emitter>
</scene>
