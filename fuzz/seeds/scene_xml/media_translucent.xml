<!-- A translucent object lit from behind: a scattering, forward-peaked (hg g = 0.6) medium inside
     a dielectric sphere, with an area light behind it facing the camera. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <integrator type="volpath"><integer name="max_depth" value="32"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world"><lookat origin="0, 0.8, 5" target="0, 0, 0" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="96"/><integer name="height" value="96"/>
            <rfilter type="box"/>
        </film>
    </sensor>
    <emitter type="constant"><rgb name="radiance" value="0.05"/></emitter>
    <shape type="rectangle">
        <transform name="to_world"><scale value="1.2"/><translate y="0.3" z="-2.5"/></transform>
        <emitter type="area"><rgb name="radiance" value="6"/></emitter>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="6"/><rotate x="1" angle="-90"/><translate y="-1"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.5"/></bsdf>
    </shape>
    <shape type="sphere">
        <bsdf type="dielectric"><float name="int_ior" value="1.33"/></bsdf>
        <medium type="homogeneous" name="interior">
            <float name="sigma_t" value="4"/>
            <rgb name="albedo" value="0.97, 0.85, 0.6"/>
            <phase type="hg"><float name="g" value="0.6"/></phase>
        </medium>
    </shape>
</scene>
