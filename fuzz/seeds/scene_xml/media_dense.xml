<!-- A dense, high-albedo object: sigma_t = 200 (400 mean free paths across), albedo 0.995,
     behind a null boundary, lit by an area light from the side and a dim sky. Hundreds of
     scattering events per path. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <integrator type="volpath"/>
    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world"><lookat origin="0, 0.8, 5" target="0, 0, 0" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="96"/><integer name="height" value="96"/>
            <rfilter type="box"/>
        </film>
    </sensor>
    <emitter type="constant"><rgb name="radiance" value="0.1"/></emitter>
    <shape type="rectangle">
        <transform name="to_world"><scale value="1"/><rotate y="1" angle="60"/><translate x="3" y="2" z="1.5"/></transform>
        <emitter type="area"><rgb name="radiance" value="10"/></emitter>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="6"/><rotate x="1" angle="-90"/><translate y="-1"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.5"/></bsdf>
    </shape>
    <shape type="sphere">
        <bsdf type="null"/>
        <medium type="homogeneous" name="interior">
            <float name="sigma_t" value="200"/>
            <rgb name="albedo" value="0.995, 0.98, 0.95"/>
        </medium>
    </shape>
</scene>
