<?xml version="1.0" encoding="utf-8"?>
<!--
  Stiff case: tiny and huge scales in one scene. A 1e-3-radius sphere and a 2e-3 box sit on a
  ground sphere of radius 1e5 (its top at y = 0), seen from 1e-2 away; light comes from a
  sphere light of radius 1e3 placed 2e5 away (subtending ~0.6 degrees, like the sun) and from a
  small disk light of radius 2e-3 close by. The spread of magnitudes (1e-3 ... 2e5) stresses
  ray offsets relative to primitive size, quadric intersection precision on the huge sphere
  and sampling of a far, huge emitter.

  The reference is rendered with Mitsuba's scalar_rgb variant, which intersects spheres in
  double precision; llvm_ad_rgb intersects them in float32 and loses most of the light here
  (image mean 0.029 against 0.18). An analytic single-bounce estimate of the disk light's
  contribution alone (numerical integration over the disk, ground taken as a plane) gives 0.142,
  scalar_rgb 0.146.
-->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="96"/>

    <integrator type="path"><integer name="max_depth" value="5"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="40"/>
        <float name="near_clip" value="0.0001"/>
        <transform name="to_world">
            <lookat origin="0, 0.004, 0.012" target="0, 0.0008, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="$res"/>
            <integer name="height" value="$res"/>
            <rfilter type="box"/>
            <string name="pixel_format" value="rgb"/>
        </film>
    </sensor>

    <shape type="sphere">
        <point name="center" x="0" y="-100000" z="0"/>
        <float name="radius" value="100000"/>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.5, 0.55, 0.45"/></bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="-0.0012" y="0.001" z="0"/>
        <float name="radius" value="0.001"/>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.85, 0.3, 0.2"/></bsdf>
    </shape>
    <shape type="cube">
        <transform name="to_world">
            <scale value="0.001"/><rotate y="1" angle="25"/><translate x="0.0015" y="0.001" z="-0.0005"/>
        </transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.3, 0.5, 0.85"/></bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="100000" y="140000" z="80000"/>
        <float name="radius" value="1000"/>
        <emitter type="area"><rgb name="radiance" value="4000"/></emitter>
    </shape>
    <shape type="disk">
        <transform name="to_world">
            <rotate x="1" angle="90"/><scale value="0.002"/><translate x="0" y="0.006" z="0.003"/>
        </transform>
        <emitter type="area"><rgb name="radiance" value="8"/></emitter>
    </shape>
</scene>
