<!-- Coloured glass: a dielectric sphere whose interior absorbs (albedo 0), on a diffuse floor
     under an area light and a dim sky. The colour comes from Beer-Lambert absorption along the
     refracted paths. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <integrator type="volpath"><integer name="max_depth" value="16"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world"><lookat origin="0, 1.6, 5" target="0, -0.2, 0" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="96"/><integer name="height" value="96"/>
            <rfilter type="box"/>
        </film>
    </sensor>
    <emitter type="constant"><rgb name="radiance" value="0.3"/></emitter>
    <shape type="rectangle">
        <transform name="to_world"><scale value="1.5"/><rotate x="1" angle="90"/><translate x="1" y="4"/></transform>
        <emitter type="area"><rgb name="radiance" value="8"/></emitter>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="6"/><rotate x="1" angle="-90"/><translate y="-1"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.7"/></bsdf>
    </shape>
    <shape type="sphere">
        <bsdf type="dielectric"><float name="int_ior" value="1.5"/></bsdf>
        <medium type="homogeneous" name="interior">
            <rgb name="sigma_t" value="0.0667, 0.3333, 1.0"/>
            <float name="scale" value="3"/>
            <float name="albedo" value="0"/>
        </medium>
    </shape>
</scene>
