<?xml version="1.0" encoding="utf-8"?>
<!-- normalmap: a bumpy/rippled tangent-space normal map (normalmap.png, make_normalmap.py) over a
     rough plastic floor (raw), an anisotropic rough metal panel (the same PNG read without `raw`,
     so sRGB-decoded before n = 2c − 1, as Mitsuba does) and a rough copper sphere (raw), under a
     low area light. Checks the perturbed frame, its tangent (∂p/∂u), the flip of invalid normals
     and the shadowing term against Mitsuba 3.9.1. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="96"/>
    <integrator type="path">
        <integer name="max_depth" value="4"/>
    </integrator>
    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world">
            <lookat origin="0, 2.4, 3.4" target="0, 0.35, 0" up="0, 1, 0"/>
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
    <texture type="bitmap" id="normals">
        <string name="filename" value="features/normalmap.png"/>
        <boolean name="raw" value="true"/>
    </texture>
    <shape type="rectangle">
        <transform name="to_world">
            <scale value="1.8"/>
            <rotate x="1" angle="-90"/>
            <rotate y="1" angle="25"/>
        </transform>
        <bsdf type="normalmap">
            <texture type="bitmap" name="normalmap">
                <string name="filename" value="features/normalmap.png"/>
                <boolean name="raw" value="true"/>
                <transform name="to_uv"><scale x="2" y="2"/></transform>
            </texture>
            <bsdf type="roughplastic">
                <rgb name="diffuse_reflectance" value="0.2, 0.35, 0.6"/>
                <float name="alpha" value="0.12"/>
            </bsdf>
        </bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.6" y="0.45"/>
            <rotate y="1" angle="-30"/>
            <translate x="-0.75" y="0.5" z="-0.6"/>
        </transform>
        <bsdf type="normalmap">
            <texture type="bitmap" name="normalmap">
                <string name="filename" value="features/normalmap.png"/>
            </texture>
            <bsdf type="roughconductor">
                <string name="material" value="Al"/>
                <string name="distribution" value="ggx"/>
                <float name="alpha_u" value="0.05"/>
                <float name="alpha_v" value="0.3"/>
            </bsdf>
        </bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" value="0.6, 0.45, 0.2"/>
        <float name="radius" value="0.45"/>
        <bsdf type="normalmap">
            <ref name="normalmap" id="normals"/>
            <bsdf type="roughconductor">
                <string name="material" value="Cu"/>
                <float name="alpha" value="0.15"/>
            </bsdf>
        </bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale value="0.5"/>
            <rotate x="1" angle="90"/>
            <rotate z="1" angle="-55"/>
            <translate x="1.9" y="1.4" z="-0.3"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="12, 11, 10"/>
        </emitter>
    </shape>
    <emitter type="constant">
        <rgb name="radiance" value="0.12, 0.12, 0.14"/>
    </emitter>
</scene>
