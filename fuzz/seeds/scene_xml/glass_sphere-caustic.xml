<?xml version="1.0" encoding="utf-8"?>
<!--
  A glass sphere (bk7 in air, Mitsuba's defaults) on a diffuse floor under a small area light:
  the sphere focuses the light into a bright caustic on the floor beside its shadow, and shows
  the refracted, inverted room. A dim sky fills the shadows. Caustics reach the floor only
  through BSDF-sampled paths (diffuse floor -> refraction twice -> light), so they are the noisy
  part of the image.
-->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <integrator type="path"><integer name="max_depth" value="16"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="38"/>
        <transform name="to_world"><lookat origin="0, 2.4, 5.2" target="0, 0.55, 0" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="160"/><integer name="height" value="128"/>
            <rfilter type="box"/>
        </film>
    </sensor>
    <emitter type="constant"><rgb name="radiance" value="0.08"/></emitter>
    <shape type="rectangle">
        <transform name="to_world"><scale value="0.45"/><rotate x="1" angle="90"/><translate x="-1.6" y="3.6" z="-1.0"/></transform>
        <emitter type="area"><rgb name="radiance" value="40"/></emitter>
    </shape>
    <!-- floor and back wall -->
    <shape type="rectangle">
        <transform name="to_world"><scale value="5"/><rotate x="1" angle="-90"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.75, 0.72, 0.68"/></bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="5"/><translate z="-3"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.35, 0.45, 0.6"/></bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="0" y="0.8" z="0"/>
        <float name="radius" value="0.8"/>
        <bsdf type="dielectric"/>
    </shape>
    <!-- something coloured behind the sphere, to be seen inverted through it -->
    <shape type="cube">
        <transform name="to_world"><scale value="0.3"/><rotate y="1" angle="30"/><translate x="0.9" y="0.3" z="-1.6"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.15, 0.1"/></bsdf>
    </shape>
</scene>
