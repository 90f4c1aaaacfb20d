<?xml version="1.0" encoding="utf-8"?>
<!--
  Stiff case: huge exponents in the classic models. Four spheres (Kd 0.2, Ks 0.7):
    top     phong exponent 1e4, phong exponent 1e5
    bottom  blinn exponent 1e4, ward (balanced) alpha 1e-3
  Lobes this narrow (angular width ~1/sqrt(n), 3e-3 rad at 1e5) need cos^n evaluated without
  overflow or cancellation near cos = 1, and samplers that draw the lobe rather than the horizon.
  Lighting as in near-mirror.xml: a small bright sphere light (highlights a few pixels), a dim
  constant environment and an emissive checkerboard wall. Mitsuba 3 has none of these models:
  its reference uses validation/mitsuba_plugins.py (registered by reference.py), written from the
  same formulas. Direct light only (max_depth 2): with deeper paths the diffuse parts pick up
  the neighbours' mirror images of the light as rare, huge caustic samples, which only add noise.
-->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="96"/>

    <integrator type="path"><integer name="max_depth" value="2"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="30"/>
        <transform name="to_world">
            <lookat origin="0, 0, 6" target="0, 0, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="$res"/>
            <integer name="height" value="$res"/>
            <rfilter type="box"/>
            <string name="pixel_format" value="rgb"/>
        </film>
    </sensor>

    <emitter type="constant"><rgb name="radiance" value="0.15, 0.17, 0.2"/></emitter>
    <shape type="sphere">
        <point name="center" x="-1.5" y="2" z="2.5"/>
        <float name="radius" value="0.6"/>
        <emitter type="area"><rgb name="radiance" value="20, 18, 15"/></emitter>
    </shape>
    <!-- Emissive checkerboard wall behind the spheres, facing the camera. -->
    <shape type="rectangle">
        <transform name="to_world"><scale value="4"/><translate z="-2"/></transform>
        <emitter type="area">
            <texture type="checkerboard" name="radiance">
                <rgb name="color0" value="0.6, 0.55, 0.5"/>
                <rgb name="color1" value="0.05, 0.08, 0.15"/>
                <transform name="to_uv"><scale x="8" y="8"/></transform>
            </texture>
        </emitter>
    </shape>

    <!-- phong, exponent 1e4 -->
    <shape type="sphere">
        <transform name="to_world">
            <scale value="0.65"/><rotate x="1" angle="-90"/><translate x="-0.75" y="0.75" z="0"/>
        </transform>
        <bsdf type="phong"><rgb name="diffuse_reflectance" value="0.2, 0.08, 0.03"/><float name="specular_reflectance" value="0.7"/><float name="exponent" value="10000"/></bsdf>
    </shape>
    <!-- phong, exponent 1e5 -->
    <shape type="sphere">
        <transform name="to_world">
            <scale value="0.65"/><rotate x="1" angle="-90"/><translate x="0.75" y="0.75" z="0"/>
        </transform>
        <bsdf type="phong"><rgb name="diffuse_reflectance" value="0.03, 0.12, 0.2"/><float name="specular_reflectance" value="0.7"/><float name="exponent" value="100000"/></bsdf>
    </shape>
    <!-- blinn, exponent 1e4 -->
    <shape type="sphere">
        <transform name="to_world">
            <scale value="0.65"/><rotate x="1" angle="-90"/><translate x="-0.75" y="-0.75" z="0"/>
        </transform>
        <bsdf type="blinn"><rgb name="diffuse_reflectance" value="0.05, 0.2, 0.08"/><float name="specular_reflectance" value="0.7"/><float name="exponent" value="10000"/></bsdf>
    </shape>
    <!-- ward (balanced), alpha 1e-3 -->
    <shape type="sphere">
        <transform name="to_world">
            <scale value="0.65"/><rotate x="1" angle="-90"/><translate x="0.75" y="-0.75" z="0"/>
        </transform>
        <bsdf type="ward"><rgb name="diffuse_reflectance" value="0.2, 0.2, 0.2"/><float name="specular_reflectance" value="0.7"/><float name="alpha" value="0.001"/></bsdf>
    </shape>
</scene>
