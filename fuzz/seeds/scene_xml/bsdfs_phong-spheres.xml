<?xml version="1.0" encoding="utf-8"?>
<!--
  The lecture's phong spheres: modified Phong (Lafortune & Willems 1994), one row per parameter:
  Kd = 0, 0.2, 0.4, 0.6, 0.8 (max channel; orange), Ks = 0.2, n = 50
  Kd = 0.5, Ks = 0, 0.1, 0.2, 0.35, 0.5, n = 50
  Kd = 0.4, Ks = 0.4, n = 1, 10, 50, 200, 1000
  Direct light only (max_depth 2): a rectangular area light (upper left, in front) and a dim
  constant environment.
  Spheres are rotated so that their poles point up (+y): the tangent dp/du runs along the
  parallels, which anisotropic models use. Rendered by luz and, through
  validation/mitsuba_plugins.py, by Mitsuba 3 (tests/classic_bsdfs_vs_mitsuba.rs).
-->
<scene version="3.0.0">
    <default name="spp" value="64"/>

    <integrator type="path">
        <integer name="max_depth" value="2"/>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="36.0"/>
        <transform name="to_world">
            <lookat origin="0, 0, 8" target="0, 0, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="256"/>
            <integer name="height" value="160"/>
            <rfilter type="gaussian"/>
            <string name="pixel_format" value="rgb"/>
            <string name="component_format" value="float32"/>
        </film>
    </sensor>

    <shape type="rectangle">
        <transform name="to_world">
            <scale value="0.75"/>
            <lookat origin="-4, 4, 6" target="0, 0, 0" up="0, 1, 0"/>
        </transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0"/></bsdf>
        <emitter type="area">
            <rgb name="radiance" value="100, 95, 90"/>
        </emitter>
    </shape>

    <emitter type="constant">
        <rgb name="radiance" value="0.05, 0.055, 0.065"/>
    </emitter>

    <!-- row 1: Kd = 0, 0.2, 0.4, 0.6, 0.8 (max channel; orange), Ks = 0.2, n = 50 -->
    <shape type="sphere">
        <transform name="to_world">
            <scale value="0.42"/>
            <rotate x="1" angle="-90"/>
            <translate x="-2.1" y="1.05" z="0"/>
        </transform>
        <bsdf type="phong">
            <rgb name="diffuse_reflectance" value="0, 0, 0"/>
            <float name="specular_reflectance" value="0.2"/>
            <float name="exponent" value="50"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <transform name="to_world">
            <scale value="0.42"/>
            <rotate x="1" angle="-90"/>
            <translate x="-1.05" y="1.05" z="0"/>
        </transform>
        <bsdf type="phong">
            <rgb name="diffuse_reflectance" value="0.2, 0.0909, 0.0364"/>
            <float name="specular_reflectance" value="0.2"/>
            <float name="exponent" value="50"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <transform name="to_world">
            <scale value="0.42"/>
            <rotate x="1" angle="-90"/>
            <translate x="0" y="1.05" z="0"/>
        </transform>
        <bsdf type="phong">
            <rgb name="diffuse_reflectance" value="0.4, 0.1818, 0.0727"/>
            <float name="specular_reflectance" value="0.2"/>
            <float name="exponent" value="50"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <transform name="to_world">
            <scale value="0.42"/>
            <rotate x="1" angle="-90"/>
            <translate x="1.05" y="1.05" z="0"/>
        </transform>
        <bsdf type="phong">
            <rgb name="diffuse_reflectance" value="0.6, 0.2727, 0.1091"/>
            <float name="specular_reflectance" value="0.2"/>
            <float name="exponent" value="50"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <transform name="to_world">
            <scale value="0.42"/>
            <rotate x="1" angle="-90"/>
            <translate x="2.1" y="1.05" z="0"/>
        </transform>
        <bsdf type="phong">
            <rgb name="diffuse_reflectance" value="0.8, 0.3636, 0.1455"/>
            <float name="specular_reflectance" value="0.2"/>
            <float name="exponent" value="50"/>
        </bsdf>
    </shape>

    <!-- row 2: Kd = 0.5, Ks = 0, 0.1, 0.2, 0.35, 0.5, n = 50 -->
    <shape type="sphere">
        <transform name="to_world">
            <scale value="0.42"/>
            <rotate x="1" angle="-90"/>
            <translate x="-2.1" y="0" z="0"/>
        </transform>
        <bsdf type="phong">
            <rgb name="diffuse_reflectance" value="0.5, 0.2273, 0.0909"/>
            <float name="specular_reflectance" value="0"/>
            <float name="exponent" value="50"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <transform name="to_world">
            <scale value="0.42"/>
            <rotate x="1" angle="-90"/>
            <translate x="-1.05" y="0" z="0"/>
        </transform>
        <bsdf type="phong">
            <rgb name="diffuse_reflectance" value="0.5, 0.2273, 0.0909"/>
            <float name="specular_reflectance" value="0.1"/>
            <float name="exponent" value="50"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <transform name="to_world">
            <scale value="0.42"/>
            <rotate x="1" angle="-90"/>
            <translate x="0" y="0" z="0"/>
        </transform>
        <bsdf type="phong">
            <rgb name="diffuse_reflectance" value="0.5, 0.2273, 0.0909"/>
            <float name="specular_reflectance" value="0.2"/>
            <float name="exponent" value="50"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <transform name="to_world">
            <scale value="0.42"/>
            <rotate x="1" angle="-90"/>
            <translate x="1.05" y="0" z="0"/>
        </transform>
        <bsdf type="phong">
            <rgb name="diffuse_reflectance" value="0.5, 0.2273, 0.0909"/>
            <float name="specular_reflectance" value="0.35"/>
            <float name="exponent" value="50"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <transform name="to_world">
            <scale value="0.42"/>
            <rotate x="1" angle="-90"/>
            <translate x="2.1" y="0" z="0"/>
        </transform>
        <bsdf type="phong">
            <rgb name="diffuse_reflectance" value="0.5, 0.2273, 0.0909"/>
            <float name="specular_reflectance" value="0.5"/>
            <float name="exponent" value="50"/>
        </bsdf>
    </shape>

    <!-- row 3: Kd = 0.4, Ks = 0.4, n = 1, 10, 50, 200, 1000 -->
    <shape type="sphere">
        <transform name="to_world">
            <scale value="0.42"/>
            <rotate x="1" angle="-90"/>
            <translate x="-2.1" y="-1.05" z="0"/>
        </transform>
        <bsdf type="phong">
            <rgb name="diffuse_reflectance" value="0.4, 0.1818, 0.0727"/>
            <float name="specular_reflectance" value="0.4"/>
            <float name="exponent" value="1"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <transform name="to_world">
            <scale value="0.42"/>
            <rotate x="1" angle="-90"/>
            <translate x="-1.05" y="-1.05" z="0"/>
        </transform>
        <bsdf type="phong">
            <rgb name="diffuse_reflectance" value="0.4, 0.1818, 0.0727"/>
            <float name="specular_reflectance" value="0.4"/>
            <float name="exponent" value="10"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <transform name="to_world">
            <scale value="0.42"/>
            <rotate x="1" angle="-90"/>
            <translate x="0" y="-1.05" z="0"/>
        </transform>
        <bsdf type="phong">
            <rgb name="diffuse_reflectance" value="0.4, 0.1818, 0.0727"/>
            <float name="specular_reflectance" value="0.4"/>
            <float name="exponent" value="50"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <transform name="to_world">
            <scale value="0.42"/>
            <rotate x="1" angle="-90"/>
            <translate x="1.05" y="-1.05" z="0"/>
        </transform>
        <bsdf type="phong">
            <rgb name="diffuse_reflectance" value="0.4, 0.1818, 0.0727"/>
            <float name="specular_reflectance" value="0.4"/>
            <float name="exponent" value="200"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <transform name="to_world">
            <scale value="0.42"/>
            <rotate x="1" angle="-90"/>
            <translate x="2.1" y="-1.05" z="0"/>
        </transform>
        <bsdf type="phong">
            <rgb name="diffuse_reflectance" value="0.4, 0.1818, 0.0727"/>
            <float name="specular_reflectance" value="0.4"/>
            <float name="exponent" value="1000"/>
        </bsdf>
    </shape>
</scene>
