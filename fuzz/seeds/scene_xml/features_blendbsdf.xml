<?xml version="1.0" encoding="utf-8"?>
<!-- blendbsdf: a floor blending a white diffuse and rough gold by a checkerboard weight (0.1 /
     0.85), a sphere blending red rough plastic with rough copper (0.4), a sphere blending smooth
     silver with glass (0.5: two delta models), and a blend of a diffuse with a blend of rough
     plastic and anisotropic rough aluminium. Smooth + delta blends are left out on purpose:
     there Mitsuba 3.9.1's sample weight is biased (see crates/luz-bsdfs/src/blendbsdf.rs). -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="96"/>
    <integrator type="path">
        <integer name="max_depth" value="6"/>
    </integrator>
    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world">
            <lookat origin="0, 2.1, 3.9" target="0, 0.4, 0" up="0, 1, 0"/>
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
        <bsdf type="blendbsdf">
            <texture type="checkerboard" name="weight">
                <float name="color0" value="0.1"/>
                <float name="color1" value="0.85"/>
                <transform name="to_uv"><scale x="5" y="5"/></transform>
            </texture>
            <bsdf type="diffuse">
                <rgb name="reflectance" value="0.75, 0.75, 0.7"/>
            </bsdf>
            <bsdf type="roughconductor">
                <string name="material" value="Au"/>
                <float name="alpha" value="0.15"/>
            </bsdf>
        </bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" value="-0.95, 0.42, 0.1"/>
        <float name="radius" value="0.42"/>
        <bsdf type="blendbsdf">
            <float name="weight" value="0.4"/>
            <bsdf type="roughplastic">
                <rgb name="diffuse_reflectance" value="0.7, 0.1, 0.08"/>
                <float name="alpha" value="0.2"/>
            </bsdf>
            <bsdf type="roughconductor">
                <string name="material" value="Cu"/>
                <float name="alpha" value="0.3"/>
            </bsdf>
        </bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" value="0, 0.42, -0.2"/>
        <float name="radius" value="0.42"/>
        <bsdf type="blendbsdf">
            <float name="weight" value="0.5"/>
            <bsdf type="conductor">
                <string name="material" value="Ag"/>
            </bsdf>
            <bsdf type="dielectric"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" value="0.95, 0.42, 0.1"/>
        <float name="radius" value="0.42"/>
        <bsdf type="blendbsdf">
            <float name="weight" value="0.65"/>
            <bsdf type="diffuse">
                <rgb name="reflectance" value="0.1, 0.3, 0.7"/>
            </bsdf>
            <bsdf type="blendbsdf">
                <float name="weight" value="0.3"/>
                <bsdf type="roughplastic">
                    <rgb name="diffuse_reflectance" value="0.2, 0.6, 0.2"/>
                </bsdf>
                <bsdf type="roughconductor">
                    <string name="material" value="Al"/>
                    <string name="distribution" value="ggx"/>
                    <float name="alpha_u" value="0.05"/>
                    <float name="alpha_v" value="0.4"/>
                </bsdf>
            </bsdf>
        </bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale value="0.6"/>
            <rotate x="1" angle="90"/>
            <rotate z="1" angle="-30"/>
            <translate x="1.2" y="2.2" z="0.8"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="10, 10, 10"/>
        </emitter>
    </shape>
    <emitter type="constant">
        <rgb name="radiance" value="0.15, 0.16, 0.2"/>
    </emitter>
</scene>
