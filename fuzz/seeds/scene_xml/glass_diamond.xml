<?xml version="1.0" encoding="utf-8"?>
<!--
  A diamond: a faceted round brilliant (diamond.obj, written by make_diamond.py; flat shaded)
  with int_ior "diamond" (2.419) in air, tilted on a dark floor under two soft lights and a grey
  sky. Its critical angle is only 24.4 degrees, so most light that enters is totally reflected
  inside several times before it leaves through the crown: the stone sparkles where a facet
  chain ends on a light, and throws small caustics on the floor.
-->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <integrator type="path"><integer name="max_depth" value="24"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="32"/>
        <transform name="to_world"><lookat origin="0, 2.6, 3.4" target="0, 0.45, 0" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="160"/><integer name="height" value="128"/>
            <rfilter type="box"/>
        </film>
    </sensor>
    <emitter type="constant"><rgb name="radiance" value="0.25"/></emitter>
    <shape type="rectangle">
        <transform name="to_world"><scale value="0.9"/><rotate x="1" angle="90"/><rotate z="1" angle="-25"/><translate x="-1.3" y="3" z="1.2"/></transform>
        <emitter type="area"><rgb name="radiance" value="9"/></emitter>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="0.6"/><rotate x="1" angle="120"/><translate x="1.6" y="2.2" z="-0.8"/></transform>
        <emitter type="area"><rgb name="radiance" value="6, 7, 9"/></emitter>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="5"/><rotate x="1" angle="-90"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.12, 0.12, 0.14"/></bsdf>
    </shape>
    <shape type="obj">
        <string name="filename" value="glass/diamond.obj"/>
        <boolean name="face_normals" value="true"/>
        <transform name="to_world"><scale value="0.6"/><rotate x="1" angle="-25"/><translate y="0.75"/></transform>
        <bsdf type="dielectric"><string name="int_ior" value="diamond"/></bsdf>
    </shape>
</scene>
