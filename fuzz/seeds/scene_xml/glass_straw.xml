<?xml version="1.0" encoding="utf-8"?>
<!--
  The straw in a glass of water: a tilted red-and-white straw (an open cylinder, diffuse on both
  sides) stands in a glass of water. The water is a closed column - a cylinder side, a disk for
  the surface, a disk for the bottom, all `dielectric` with int_ior "water" and normals pointing
  out of the water - inside a thin glass wall (`thindielectric` cylinder and bottom disk). Seen
  from the side just above the water line, the submerged part of the straw is shifted and
  magnified by the refraction at the curved side of the glass: the straw looks broken at the
  surface. A sky and a large soft light from the front light the scene.
-->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <integrator type="path"><integer name="max_depth" value="24"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="34"/>
        <transform name="to_world"><lookat origin="0.3, 1.25, 3.6" target="0, 0.85, 0" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="128"/><integer name="height" value="160"/>
            <rfilter type="box"/>
        </film>
    </sensor>
    <emitter type="constant"><rgb name="radiance" value="0.6, 0.65, 0.7"/></emitter>
    <shape type="rectangle">
        <transform name="to_world"><scale x="1.5" y="1"/><rotate x="1" angle="150"/><translate x="1" y="3" z="3"/></transform>
        <emitter type="area"><rgb name="radiance" value="3"/></emitter>
    </shape>
    <!-- table and a striped backdrop, so the refraction shows -->
    <shape type="rectangle">
        <transform name="to_world"><scale value="4"/><rotate x="1" angle="-90"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.55, 0.45, 0.35"/></bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale x="4" y="3"/><translate z="-1.5"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.8"/></bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale x="4" y="0.12"/><translate y="0.6" z="-1.49"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.1, 0.2, 0.6"/></bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale x="4" y="0.12"/><translate y="1.3" z="-1.49"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.1, 0.2, 0.6"/></bsdf>
    </shape>
    <!-- the glass: a thin wall and bottom -->
    <shape type="cylinder">
        <point name="p0" x="0" y="0" z="0"/><point name="p1" x="0" y="1.55" z="0"/>
        <float name="radius" value="0.53"/>
        <bsdf type="thindielectric"/>
    </shape>
    <shape type="disk">
        <transform name="to_world"><scale value="0.53"/><rotate x="1" angle="90"/><translate y="0.002"/></transform>
        <bsdf type="thindielectric"/>
    </shape>
    <!-- the water: side, surface (normal up) and bottom (normal down) -->
    <bsdf type="dielectric" id="water">
        <string name="int_ior" value="water"/>
        <string name="ext_ior" value="air"/>
    </bsdf>
    <shape type="cylinder">
        <point name="p0" x="0" y="0.02" z="0"/><point name="p1" x="0" y="1.0" z="0"/>
        <float name="radius" value="0.5"/>
        <ref id="water"/>
    </shape>
    <shape type="disk">
        <transform name="to_world"><scale value="0.5"/><rotate x="1" angle="-90"/><translate y="1.0"/></transform>
        <ref id="water"/>
    </shape>
    <shape type="disk">
        <transform name="to_world"><scale value="0.5"/><rotate x="1" angle="90"/><translate y="0.02"/></transform>
        <ref id="water"/>
    </shape>
    <!-- the straw -->
    <shape type="cylinder">
        <point name="p0" x="-0.22" y="0.08" z="0.15"/><point name="p1" x="0.45" y="1.75" z="-0.05"/>
        <float name="radius" value="0.045"/>
        <bsdf type="twosided"><bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.1, 0.1"/></bsdf></bsdf>
    </shape>
</scene>
