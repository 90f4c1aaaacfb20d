<?xml version="1.0" encoding="utf-8"?>
<!-- Textures: a checkerboard floor, a bitmap sphere (bilinear, repeat), a bitmap panel (nearest, mirror, to_uv) and an area light whose radiance is a bitmap. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <integrator type="path">
        <integer name="max_depth" value="3"/>
    </integrator>
    <sensor type="perspective">
        <float name="fov" value="45"/>
        <transform name="to_world">
            <lookat origin="0, 3.2, 4.2" target="0, 0.3, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="128"/>
            <integer name="height" value="128"/>
            <rfilter type="box"/>
            <string name="pixel_format" value="rgb"/>
        </film>
    </sensor>
    <shape type="rectangle">
        <transform name="to_world">
            <scale value="3"/>
            <rotate x="1" angle="-90"/>
        </transform>
        <bsdf type="diffuse">
            <texture type="checkerboard" name="reflectance">
                <rgb name="color0" value="0.8, 0.8, 0.75"/>
                <rgb name="color1" value="0.1, 0.15, 0.3"/>
                <transform name="to_uv"><scale x="6" y="6"/></transform>
            </texture>
        </bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" value="0.7, 0.6, 0"/>
        <float name="radius" value="0.6"/>
        <bsdf type="diffuse">
            <texture type="bitmap" name="reflectance">
                <string name="filename" value="lights/texture.png"/>
            </texture>
        </bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.7" y="0.7"/>
            <rotate y="1" angle="20"/>
            <translate x="-1.2" y="0.7" z="-0.5"/>
        </transform>
        <bsdf type="diffuse">
            <texture type="bitmap" name="reflectance">
                <string name="filename" value="lights/texture.png"/>
                <string name="filter_type" value="nearest"/>
                <string name="wrap_mode" value="mirror"/>
                <transform name="to_uv"><scale x="2" y="1.5"/><translate x="-0.3"/></transform>
            </texture>
        </bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="1.2" y="0.6"/>
            <rotate x="1" angle="90"/>
            <translate y="3"/>
        </transform>
        <emitter type="area">
            <texture type="bitmap" name="radiance">
                <string name="filename" value="lights/emission.png"/>
            </texture>
        </emitter>
    </shape>
    <emitter type="point">
        <point name="position" value="1, 2.5, 2.5"/>
        <rgb name="intensity" value="6, 6, 6"/>
    </emitter>
</scene>
