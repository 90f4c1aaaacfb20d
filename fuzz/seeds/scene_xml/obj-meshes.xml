<?xml version="1.0" encoding="utf-8"?>
<!--
  Shading of obj meshes, left to right:
  1. OBJ with vertex normals (vn): smooth shading from the file's normals;
  2. OBJ without normals: smooth shading from vertex normals averaged from the faces
     (angle-weighted, as Mitsuba 3 recomputes them);
  3. the same file with face_normals="true": flat shading;
  4. an analytic sphere for comparison.
  Renders identically in Mitsuba 3 and luz.
-->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="192"/>

    <integrator type="path"><integer name="max_depth" value="6"/></integrator>

    <sensor type="perspective">
        <float name="fov" value="36"/>
        <transform name="to_world"><lookat origin="0, 3, 8" target="0, 0.35, 0" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="$res"/>
            <integer name="height" value="$res"/>
            <rfilter type="gaussian"/>
            <string name="pixel_format" value="rgb"/>
            <string name="component_format" value="float32"/>
        </film>
    </sensor>

    <bsdf type="diffuse" id="clay"><rgb name="reflectance" value="0.75, 0.55, 0.4"/></bsdf>
    <bsdf type="diffuse" id="floor"><rgb name="reflectance" value="0.5"/></bsdf>

    <shape type="obj">
        <string name="filename" value="meshes/sphere_smooth.obj"/>
        <transform name="to_world"><scale value="0.55"/><translate x="-1.8" y="0.55" z="0"/></transform>
        <ref id="clay"/>
    </shape>
    <shape type="obj">
        <string name="filename" value="meshes/sphere_flat.obj"/>
        <transform name="to_world"><scale value="0.55"/><translate x="-0.6" y="0.55" z="0"/></transform>
        <ref id="clay"/>
    </shape>
    <shape type="obj">
        <string name="filename" value="meshes/sphere_flat.obj"/>
        <boolean name="face_normals" value="true"/>
        <transform name="to_world"><scale value="0.55"/><translate x="0.6" y="0.55" z="0"/></transform>
        <ref id="clay"/>
    </shape>
    <shape type="sphere">
        <point name="center" x="1.8" y="0.55" z="0"/>
        <float name="radius" value="0.55"/>
        <ref id="clay"/>
    </shape>

    <shape type="rectangle">
        <transform name="to_world"><rotate x="1" angle="-90"/><scale value="6"/></transform>
        <ref id="floor"/>
    </shape>

    <shape type="rectangle">
        <transform name="to_world">
            <scale x="1.5" y="0.8" z="1"/>
            <rotate x="1" angle="60"/>
            <translate x="-1" y="4" z="3"/>
        </transform>
        <emitter type="area"><rgb name="radiance" value="9, 8.5, 8"/></emitter>
    </shape>
    <emitter type="constant"><rgb name="radiance" value="0.08, 0.1, 0.14"/></emitter>
</scene>
