<?xml version="1.0" encoding="utf-8"?>
<!-- mask: a checkerboard-masked panel (opacity 0.15 / 0.9 over a two-sided diffuse) between an
     area light and the floor, and a half-transparent one-sided rough-metal sphere. With Mitsuba's
     `path`, shadow rays stop at masked surfaces and a pass-through counts one towards max_depth
     (3 here: the floor under the panel is lit only through BSDF-sampled pass-throughs that
     reach the light on the third segment). -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="96"/>
    <integrator type="path">
        <integer name="max_depth" value="3"/>
    </integrator>
    <sensor type="perspective">
        <float name="fov" value="42"/>
        <transform name="to_world">
            <lookat origin="0, 2.0, 3.8" target="0, 0.55, 0" up="0, 1, 0"/>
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
    <shape type="rectangle">
        <transform name="to_world">
            <scale value="2.5"/>
            <rotate x="1" angle="-90"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.7, 0.7, 0.65"/>
        </bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale value="0.8"/>
            <rotate x="1" angle="-90"/>
            <rotate z="1" angle="10"/>
            <translate x="-0.35" y="1.0"/>
        </transform>
        <bsdf type="mask">
            <texture type="checkerboard" name="opacity">
                <float name="color0" value="0.15"/>
                <float name="color1" value="0.9"/>
                <transform name="to_uv"><scale x="4" y="4"/></transform>
            </texture>
            <bsdf type="twosided">
                <bsdf type="diffuse">
                    <rgb name="reflectance" value="0.8, 0.3, 0.2"/>
                </bsdf>
            </bsdf>
        </bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" value="1.05, 0.45, 0.35"/>
        <float name="radius" value="0.45"/>
        <bsdf type="mask">
            <float name="opacity" value="0.5"/>
            <bsdf type="roughconductor">
                <string name="material" value="Au"/>
                <float name="alpha" value="0.25"/>
            </bsdf>
        </bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale value="0.6"/>
            <rotate x="1" angle="90"/>
            <translate x="-0.2" y="2.3" z="-0.1"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="9, 9, 9"/>
        </emitter>
    </shape>
    <emitter type="constant">
        <rgb name="radiance" value="0.08, 0.09, 0.12"/>
    </emitter>
</scene>
