<?xml version="1.0" encoding="utf-8"?>
<!--
  The lecture's Ward spheres: anisotropic Ward and its corrections, one row per parameter:
  balanced, Kd = 0, 0.2, 0.4, 0.6, 0.8 (max channel; orange), Ks = 0.2, alpha = 0.1
  balanced, Kd = 0.5, Ks = 0, 0.1, 0.2, 0.35, 0.5, alpha = 0.1
  balanced, Kd = 0.4, Ks = 0.4, alpha = 0.03, 0.06, 0.12, 0.25, 0.5
  Kd = 0.3, Ks = 0.4: ward, ward-duer, balanced at alpha 0.15; balanced (0.04, 0.3); ward-duer (0.3, 0.04)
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

    <!-- row 1: balanced, Kd = 0, 0.2, 0.4, 0.6, 0.8 (max channel; orange), Ks = 0.2, alpha = 0.1 -->
    <shape type="sphere">
        <transform name="to_world">
            <scale value="0.34"/>
            <rotate x="1" angle="-90"/>
            <translate x="-2.1" y="1.2" z="0"/>
        </transform>
        <bsdf type="ward">
            <rgb name="diffuse_reflectance" value="0, 0, 0"/>
            <float name="specular_reflectance" value="0.2"/>
            <float name="alpha" value="0.1"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <transform name="to_world">
            <scale value="0.34"/>
            <rotate x="1" angle="-90"/>
            <translate x="-1.05" y="1.2" z="0"/>
        </transform>
        <bsdf type="ward">
            <rgb name="diffuse_reflectance" value="0.2, 0.0909, 0.0364"/>
            <float name="specular_reflectance" value="0.2"/>
            <float name="alpha" value="0.1"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <transform name="to_world">
            <scale value="0.34"/>
            <rotate x="1" angle="-90"/>
            <translate x="0" y="1.2" z="0"/>
        </transform>
        <bsdf type="ward">
            <rgb name="diffuse_reflectance" value="0.4, 0.1818, 0.0727"/>
            <float name="specular_reflectance" value="0.2"/>
            <float name="alpha" value="0.1"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <transform name="to_world">
            <scale value="0.34"/>
            <rotate x="1" angle="-90"/>
            <translate x="1.05" y="1.2" z="0"/>
        </transform>
        <bsdf type="ward">
            <rgb name="diffuse_reflectance" value="0.6, 0.2727, 0.1091"/>
            <float name="specular_reflectance" value="0.2"/>
            <float name="alpha" value="0.1"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <transform name="to_world">
            <scale value="0.34"/>
            <rotate x="1" angle="-90"/>
            <translate x="2.1" y="1.2" z="0"/>
        </transform>
        <bsdf type="ward">
            <rgb name="diffuse_reflectance" value="0.8, 0.3636, 0.1455"/>
            <float name="specular_reflectance" value="0.2"/>
            <float name="alpha" value="0.1"/>
        </bsdf>
    </shape>

    <!-- row 2: balanced, Kd = 0.5, Ks = 0, 0.1, 0.2, 0.35, 0.5, alpha = 0.1 -->
    <shape type="sphere">
        <transform name="to_world">
            <scale value="0.34"/>
            <rotate x="1" angle="-90"/>
            <translate x="-2.1" y="0.4" z="0"/>
        </transform>
        <bsdf type="ward">
            <rgb name="diffuse_reflectance" value="0.5, 0.2273, 0.0909"/>
            <float name="specular_reflectance" value="0"/>
            <float name="alpha" value="0.1"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <transform name="to_world">
            <scale value="0.34"/>
            <rotate x="1" angle="-90"/>
            <translate x="-1.05" y="0.4" z="0"/>
        </transform>
        <bsdf type="ward">
            <rgb name="diffuse_reflectance" value="0.5, 0.2273, 0.0909"/>
            <float name="specular_reflectance" value="0.1"/>
            <float name="alpha" value="0.1"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <transform name="to_world">
            <scale value="0.34"/>
            <rotate x="1" angle="-90"/>
            <translate x="0" y="0.4" z="0"/>
        </transform>
        <bsdf type="ward">
            <rgb name="diffuse_reflectance" value="0.5, 0.2273, 0.0909"/>
            <float name="specular_reflectance" value="0.2"/>
            <float name="alpha" value="0.1"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <transform name="to_world">
            <scale value="0.34"/>
            <rotate x="1" angle="-90"/>
            <translate x="1.05" y="0.4" z="0"/>
        </transform>
        <bsdf type="ward">
            <rgb name="diffuse_reflectance" value="0.5, 0.2273, 0.0909"/>
            <float name="specular_reflectance" value="0.35"/>
            <float name="alpha" value="0.1"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <transform name="to_world">
            <scale value="0.34"/>
            <rotate x="1" angle="-90"/>
            <translate x="2.1" y="0.4" z="0"/>
        </transform>
        <bsdf type="ward">
            <rgb name="diffuse_reflectance" value="0.5, 0.2273, 0.0909"/>
            <float name="specular_reflectance" value="0.5"/>
            <float name="alpha" value="0.1"/>
        </bsdf>
    </shape>

    <!-- row 3: balanced, Kd = 0.4, Ks = 0.4, alpha = 0.03, 0.06, 0.12, 0.25, 0.5 -->
    <shape type="sphere">
        <transform name="to_world">
            <scale value="0.34"/>
            <rotate x="1" angle="-90"/>
            <translate x="-2.1" y="-0.4" z="0"/>
        </transform>
        <bsdf type="ward">
            <rgb name="diffuse_reflectance" value="0.4, 0.1818, 0.0727"/>
            <float name="specular_reflectance" value="0.4"/>
            <float name="alpha" value="0.03"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <transform name="to_world">
            <scale value="0.34"/>
            <rotate x="1" angle="-90"/>
            <translate x="-1.05" y="-0.4" z="0"/>
        </transform>
        <bsdf type="ward">
            <rgb name="diffuse_reflectance" value="0.4, 0.1818, 0.0727"/>
            <float name="specular_reflectance" value="0.4"/>
            <float name="alpha" value="0.06"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <transform name="to_world">
            <scale value="0.34"/>
            <rotate x="1" angle="-90"/>
            <translate x="0" y="-0.4" z="0"/>
        </transform>
        <bsdf type="ward">
            <rgb name="diffuse_reflectance" value="0.4, 0.1818, 0.0727"/>
            <float name="specular_reflectance" value="0.4"/>
            <float name="alpha" value="0.12"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <transform name="to_world">
            <scale value="0.34"/>
            <rotate x="1" angle="-90"/>
            <translate x="1.05" y="-0.4" z="0"/>
        </transform>
        <bsdf type="ward">
            <rgb name="diffuse_reflectance" value="0.4, 0.1818, 0.0727"/>
            <float name="specular_reflectance" value="0.4"/>
            <float name="alpha" value="0.25"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <transform name="to_world">
            <scale value="0.34"/>
            <rotate x="1" angle="-90"/>
            <translate x="2.1" y="-0.4" z="0"/>
        </transform>
        <bsdf type="ward">
            <rgb name="diffuse_reflectance" value="0.4, 0.1818, 0.0727"/>
            <float name="specular_reflectance" value="0.4"/>
            <float name="alpha" value="0.5"/>
        </bsdf>
    </shape>

    <!-- row 4: Kd = 0.3, Ks = 0.4: ward, ward-duer, balanced at alpha 0.15; balanced (0.04, 0.3); ward-duer (0.3, 0.04) -->
    <shape type="sphere">
        <transform name="to_world">
            <scale value="0.34"/>
            <rotate x="1" angle="-90"/>
            <translate x="-2.1" y="-1.2" z="0"/>
        </transform>
        <bsdf type="ward">
            <string name="variant" value="ward"/>
            <rgb name="diffuse_reflectance" value="0.3, 0.1364, 0.0545"/>
            <float name="specular_reflectance" value="0.4"/>
            <float name="alpha" value="0.15"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <transform name="to_world">
            <scale value="0.34"/>
            <rotate x="1" angle="-90"/>
            <translate x="-1.05" y="-1.2" z="0"/>
        </transform>
        <bsdf type="ward">
            <string name="variant" value="ward-duer"/>
            <rgb name="diffuse_reflectance" value="0.3, 0.1364, 0.0545"/>
            <float name="specular_reflectance" value="0.4"/>
            <float name="alpha" value="0.15"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <transform name="to_world">
            <scale value="0.34"/>
            <rotate x="1" angle="-90"/>
            <translate x="0" y="-1.2" z="0"/>
        </transform>
        <bsdf type="ward">
            <string name="variant" value="balanced"/>
            <rgb name="diffuse_reflectance" value="0.3, 0.1364, 0.0545"/>
            <float name="specular_reflectance" value="0.4"/>
            <float name="alpha" value="0.15"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <transform name="to_world">
            <scale value="0.34"/>
            <rotate x="1" angle="-90"/>
            <translate x="1.05" y="-1.2" z="0"/>
        </transform>
        <bsdf type="ward">
            <string name="variant" value="balanced"/>
            <rgb name="diffuse_reflectance" value="0.3, 0.1364, 0.0545"/>
            <float name="specular_reflectance" value="0.4"/>
            <float name="alpha_u" value="0.04"/>
            <float name="alpha_v" value="0.3"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <transform name="to_world">
            <scale value="0.34"/>
            <rotate x="1" angle="-90"/>
            <translate x="2.1" y="-1.2" z="0"/>
        </transform>
        <bsdf type="ward">
            <string name="variant" value="ward-duer"/>
            <rgb name="diffuse_reflectance" value="0.3, 0.1364, 0.0545"/>
            <float name="specular_reflectance" value="0.4"/>
            <float name="alpha_u" value="0.3"/>
            <float name="alpha_v" value="0.04"/>
        </bsdf>
    </shape>
</scene>
