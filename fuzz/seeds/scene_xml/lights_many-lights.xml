<?xml version="1.0" encoding="utf-8"?>
<!-- Many lights of very different power over a floor and a sphere: 24 point lights (intensities
     spanning a factor 1000), one spot and one dim directional light. Used to compare emitter
     selection in proportion to power with uniform selection (tests/lights_selection.rs). -->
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
        <bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.7, 0.7"/></bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" value="0, 0.6, 0"/>
        <float name="radius" value="0.6"/>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.5, 0.3"/></bsdf>
    </shape>
    <emitter type="point">
        <point name="position" value="1.2000, 0.2500, 0.0000"/>
        <rgb name="intensity" value="0.02, 0.016, 0.012"/>
    </emitter>
    <emitter type="point">
        <point name="position" value="1.5938, 0.7500, 0.4271"/>
        <rgb name="intensity" value="0.098226, 0.13097, 0.16371"/>
    </emitter>
    <emitter type="point">
        <point name="position" value="1.8187, 1.2500, 1.0500"/>
        <rgb name="intensity" value="1.206, 1.34, 0.93803"/>
    </emitter>
    <emitter type="point">
        <point name="position" value="0.8485, 1.7500, 0.8485"/>
        <rgb name="intensity" value="10.969, 8.7751, 6.5813"/>
    </emitter>
    <emitter type="point">
        <point name="position" value="0.8250, 0.2500, 1.4289"/>
        <rgb name="intensity" value="0.039895, 0.053194, 0.066492"/>
    </emitter>
    <emitter type="point">
        <point name="position" value="0.5435, 0.7500, 2.0284"/>
        <rgb name="intensity" value="0.48984, 0.54427, 0.38099"/>
    </emitter>
    <emitter type="point">
        <point name="position" value="0.0000, 1.2500, 1.2000"/>
        <rgb name="intensity" value="4.4551, 3.5641, 2.6731"/>
    </emitter>
    <emitter type="point">
        <point name="position" value="-0.4271, 1.7500, 1.5938"/>
        <rgb name="intensity" value="0.016204, 0.021605, 0.027006"/>
    </emitter>
    <emitter type="point">
        <point name="position" value="-1.0500, 0.2500, 1.8187"/>
        <rgb name="intensity" value="0.19895, 0.22106, 0.15474"/>
    </emitter>
    <emitter type="point">
        <point name="position" value="-0.8485, 0.7500, 0.8485"/>
        <rgb name="intensity" value="1.8095, 1.4476, 1.0857"/>
    </emitter>
    <emitter type="point">
        <point name="position" value="-1.4289, 1.2500, 0.8250"/>
        <rgb name="intensity" value="8.8868, 11.849, 14.811"/>
    </emitter>
    <emitter type="point">
        <point name="position" value="-2.0284, 1.7500, 0.5435"/>
        <rgb name="intensity" value="0.080807, 0.089785, 0.06285"/>
    </emitter>
    <emitter type="point">
        <point name="position" value="-1.2000, 0.2500, 0.0000"/>
        <rgb name="intensity" value="0.73493, 0.58795, 0.44096"/>
    </emitter>
    <emitter type="point">
        <point name="position" value="-1.5938, 0.7500, -0.4271"/>
        <rgb name="intensity" value="3.6095, 4.8126, 6.0158"/>
    </emitter>
    <emitter type="point">
        <point name="position" value="-1.8187, 1.2500, -1.0500"/>
        <rgb name="intensity" value="0.03282, 0.036467, 0.025527"/>
    </emitter>
    <emitter type="point">
        <point name="position" value="-0.8485, 1.7500, -0.8485"/>
        <rgb name="intensity" value="0.2985, 0.2388, 0.1791"/>
    </emitter>
    <emitter type="point">
        <point name="position" value="-0.8250, 0.2500, -1.4289"/>
        <rgb name="intensity" value="1.466, 1.9547, 2.4434"/>
    </emitter>
    <emitter type="point">
        <point name="position" value="-0.5435, 0.7500, -2.0284"/>
        <rgb name="intensity" value="18, 20, 14"/>
    </emitter>
    <emitter type="point">
        <point name="position" value="-0.0000, 1.2500, -1.2000"/>
        <rgb name="intensity" value="0.12124, 0.09699, 0.072743"/>
    </emitter>
    <emitter type="point">
        <point name="position" value="0.4271, 1.7500, -1.5938"/>
        <rgb name="intensity" value="0.59543, 0.79391, 0.99239"/>
    </emitter>
    <emitter type="point">
        <point name="position" value="1.0500, 0.2500, -1.8187"/>
        <rgb name="intensity" value="7.3109, 8.1232, 5.6862"/>
    </emitter>
    <emitter type="point">
        <point name="position" value="0.8485, 0.7500, -0.8485"/>
        <rgb name="intensity" value="0.049242, 0.039393, 0.029545"/>
    </emitter>
    <emitter type="point">
        <point name="position" value="1.4289, 1.2500, -0.8250"/>
        <rgb name="intensity" value="0.24184, 0.32245, 0.40307"/>
    </emitter>
    <emitter type="point">
        <point name="position" value="2.0284, 1.7500, -0.5435"/>
        <rgb name="intensity" value="2.9694, 3.2993, 2.3095"/>
    </emitter>
    <emitter type="spot">
        <rgb name="intensity" value="30, 30, 30"/>
        <float name="cutoff_angle" value="25"/>
        <transform name="to_world">
            <lookat origin="0, 4, 0.5" target="0, 0, 0" up="0, 0, 1"/>
        </transform>
    </emitter>
    <emitter type="directional">
        <vector name="direction" value="0.3, -1, -0.4"/>
        <rgb name="irradiance" value="0.05, 0.05, 0.06"/>
    </emitter>
</scene>
