<?xml version="1.0" encoding="utf-8"?>
<!--
  Stiff case: glass and metal seen at grazing angles. The camera looks down a narrow open-topped
  corridor (0.1 wide, 6 long) from its mouth, with a 10-degree field of view, so every visible
  wall and floor point is seen at 85 to 90 degrees from its normal (89 degrees at 3 units):
    left wall   smooth conductor (gold)
    right wall  roughconductor, GGX, alpha 0.1 (copper)
    floor       a smooth dielectric interface (bk7) over a diffuse checkerboard 0.25 below it,
                immersed in the glass
  At the far end an emissive checkerboard wall; above, a constant sky. Paths bounce between the
  walls many times at grazing angles (Fresnel near 1, cos theta down to ~1e-3), refract into the
  glass at its critical angle, and test ray offsets on surfaces hit almost edge-on.

  Mitsuba 3.9.1's reference is about 0.2-0.3% dark here (luz/Mitsuba image means +0.36/+0.22/
  +0.16% in R/G/B for llvm_ad_rgb, +0.28/+0.22/+0.17% for scalar_rgb, 8 x 256 spp of luz), below
  what the quick cross-check resolves (its mean tolerance is ~0.8%). The cause is Mitsuba's ray
  offset, (1 + max|p|) * 8.9e-5, a few 1e-4 here, i.e. a few tenths of a percent of the 0.1-wide
  corridor at every bounce. In a cheaper variant (right wall roughconductor without Fresnel,
  floor a perfect mirror, max_depth 3; Mitsuba 0.15% dark at the origin), moving the whole
  scene by +10 and +100 in x leaves luz at 0.11513/0.11512/0.11502 (R) but takes Mitsuba from
  0.11495 to 0.11449 and 0.10892, linear in the offset; extrapolated to zero offset Mitsuba
  gives 0.1151, luz's value.
-->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="96"/>

    <integrator type="path"><integer name="max_depth" value="12"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="10"/>
        <transform name="to_world">
            <lookat origin="0, 0, 0" target="0, 0, -1" up="0, 1, 0"/>
        </transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="$res"/>
            <integer name="height" value="$res"/>
            <rfilter type="box"/>
            <string name="pixel_format" value="rgb"/>
        </film>
    </sensor>

    <emitter type="constant"><rgb name="radiance" value="0.5, 0.6, 0.8"/></emitter>
    <!-- The far end: 2 x 2, facing the camera. -->
    <shape type="rectangle">
        <transform name="to_world"><translate z="-6"/></transform>
        <emitter type="area">
            <texture type="checkerboard" name="radiance">
                <rgb name="color0" value="1, 0.85, 0.7"/>
                <rgb name="color1" value="0.1, 0.15, 0.3"/>
                <transform name="to_uv"><scale x="20" y="20"/></transform>
            </texture>
        </emitter>
    </shape>
    <!-- Left wall: x = -0.05, facing +x, z from 0 to -6, y from -0.05 to 1. -->
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="3" y="0.525" z="1"/>
            <rotate y="1" angle="90"/>
            <translate x="-0.05" y="0.475" z="-3"/>
        </transform>
        <bsdf type="conductor"><string name="material" value="Au"/></bsdf>
    </shape>
    <!-- Right wall: x = 0.05, facing -x. -->
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="3" y="0.525" z="1"/>
            <rotate y="1" angle="-90"/>
            <translate x="0.05" y="0.475" z="-3"/>
        </transform>
        <bsdf type="roughconductor">
            <string name="material" value="Cu"/>
            <string name="distribution" value="ggx"/>
            <float name="alpha" value="0.1"/>
        </bsdf>
    </shape>
    <!-- Floor: a glass interface at y = -0.05 facing up, between the walls. -->
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.05" y="3" z="1"/>
            <rotate x="1" angle="-90"/>
            <translate y="-0.05" z="-3"/>
        </transform>
        <bsdf type="dielectric"/>
    </shape>
    <!-- Under the glass: a diffuse checkerboard. -->
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="1" y="3" z="1"/>
            <rotate x="1" angle="-90"/>
            <translate y="-0.3" z="-3"/>
        </transform>
        <bsdf type="diffuse">
            <texture type="checkerboard" name="reflectance">
                <rgb name="color0" value="0.8, 0.7, 0.5"/>
                <rgb name="color1" value="0.1, 0.1, 0.1"/>
                <transform name="to_uv"><scale x="4" y="24"/></transform>
            </texture>
        </bsdf>
    </shape>
</scene>
