<?xml version="1.0" encoding="utf-8"?>
<!--
  An optical fibre: a fused-quartz rod (a cylinder closed by two disks, `dielectric` with int_ior
  "fused quartz", 1.458) 2.4 units long and 0.2 thick lies just above a dark table. At its back end a
  disk light sits inside a black sleeve (an open cylinder, black on both sides), facing the end
  of the rod: the only light that leaves the sleeve is what enters the rod. Light refracted in
  through the end face travels within 43.3 degrees of the axis, so it meets the side at more than
  46.7 degrees from its normal, beyond the critical angle (43.3 degrees): it is totally reflected,
  up to a dozen times, all the way to the front end, which
  glows: seen from the front, its end face shows the light at the other end. A faint sky shows
  the rod. (The light leaving the far end also falls on the table as a caustic, which a path
  tracer finds only when a path from the table happens to hit the rod's end: the table is dark
  to keep that noise moderate.)
  Russian roulette is off (rr_depth = max_depth = 100) so that the long chains of total
  internal reflection are followed to the end in both renderers.
-->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <integrator type="path">
        <integer name="max_depth" value="100"/>
        <integer name="rr_depth" value="100"/>
    </integrator>
    <sensor type="perspective">
        <float name="fov" value="42"/>
        <transform name="to_world"><lookat origin="2.3, 0.75, 1.1" target="0.2, 0.1, -0.1" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="192"/><integer name="height" value="128"/>
            <rfilter type="box"/>
        </film>
    </sensor>
    <emitter type="constant"><rgb name="radiance" value="0.03"/></emitter>
    <!-- a dark table -->
    <shape type="rectangle">
        <transform name="to_world"><scale value="4"/><rotate x="1" angle="-90"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.15"/></bsdf>
    </shape>
    <!-- the fibre: side and end faces, normals out of the glass -->
    <bsdf type="dielectric" id="quartz"><string name="int_ior" value="fused quartz"/></bsdf>
    <shape type="cylinder">
        <point name="p0" x="-1.2" y="0.12" z="0"/><point name="p1" x="1.2" y="0.12" z="0"/>
        <float name="radius" value="0.1"/>
        <ref id="quartz"/>
    </shape>
    <shape type="disk">
        <transform name="to_world"><scale value="0.1"/><rotate y="1" angle="-90"/><translate x="-1.2" y="0.12"/></transform>
        <ref id="quartz"/>
    </shape>
    <shape type="disk">
        <transform name="to_world"><scale value="0.1"/><rotate y="1" angle="90"/><translate x="1.2" y="0.12"/></transform>
        <ref id="quartz"/>
    </shape>
    <!-- the light in its sleeve -->
    <bsdf type="diffuse" id="black"><rgb name="reflectance" value="0"/></bsdf>
    <shape type="disk">
        <transform name="to_world"><scale value="0.1"/><rotate y="1" angle="90"/><translate x="-1.203" y="0.12"/></transform>
        <emitter type="area"><rgb name="radiance" value="40"/></emitter>
        <ref id="black"/>
    </shape>
    <shape type="cylinder">
        <point name="p0" x="-1.32" y="0.12" z="0"/><point name="p1" x="-1.0" y="0.12" z="0"/>
        <float name="radius" value="0.104"/>
        <bsdf type="twosided"><ref id="black"/></bsdf>
    </shape>
</scene>
