<?xml version="1.0" encoding="utf-8"?>
<!--
  Frosted glass: a pane of etched glass (a thin box, `roughdielectric` Beckmann alpha = 0.25)
  stands in front of three coloured balls, which it blurs; beside it a rough GGX glass sphere
  (alpha = 0.08) and a sandblasted one (GGX alpha = 0.5), under a soft light and a sky.
  Rough transmission has a density, so next-event estimation works through it (unlike smooth
  glass) and the light is sampled from points behind the pane.
-->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <integrator type="path"><integer name="max_depth" value="16"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world"><lookat origin="0, 1.5, 4.6" target="0, 0.55, 0" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="160"/><integer name="height" value="128"/>
            <rfilter type="box"/>
        </film>
    </sensor>
    <emitter type="constant"><rgb name="radiance" value="0.3"/></emitter>
    <shape type="rectangle">
        <transform name="to_world"><scale value="1.0"/><rotate x="1" angle="110"/><translate x="0.5" y="3.2" z="2"/></transform>
        <emitter type="area"><rgb name="radiance" value="6"/></emitter>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="5"/><rotate x="1" angle="-90"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.6"/></bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="5"/><translate z="-2.5"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.5, 0.5, 0.45"/></bsdf>
    </shape>
    <!-- the etched pane and what stands behind it -->
    <shape type="cube">
        <transform name="to_world"><scale x="0.9" y="0.7" z="0.03"/><translate x="-0.75" y="0.7" z="0.2"/></transform>
        <bsdf type="roughdielectric">
            <string name="distribution" value="beckmann"/>
            <float name="alpha" value="0.25"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="-1.3" y="0.25" z="-0.6"/><float name="radius" value="0.25"/>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.1, 0.1"/></bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="-0.75" y="0.25" z="-0.9"/><float name="radius" value="0.25"/>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.1, 0.7, 0.1"/></bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="-0.2" y="0.25" z="-0.6"/><float name="radius" value="0.25"/>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.1, 0.2, 0.8"/></bsdf>
    </shape>
    <!-- rough glass spheres -->
    <shape type="sphere">
        <point name="center" x="0.55" y="0.4" z="0.3"/><float name="radius" value="0.4"/>
        <bsdf type="roughdielectric">
            <string name="distribution" value="ggx"/>
            <float name="alpha" value="0.08"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="1.45" y="0.35" z="-0.2"/><float name="radius" value="0.35"/>
        <bsdf type="roughdielectric">
            <string name="distribution" value="ggx"/>
            <float name="alpha" value="0.5"/>
            <string name="int_ior" value="acrylic glass"/>
        </bsdf>
    </shape>
</scene>
