<!-- Stiff case: a small dense object with albedo 0.999 (issue 6): a sphere of radius 0.2 with
     sigma_t = $sigma (1000 by default: 200 mean free paths in its radius; -D sigma=1e4 gives 2000)
     behind a null boundary, so a path makes ~1000 scattering events before it is absorbed or
     leaves. Lit by a tilted area light and a dim sky above a diffuse floor. Small film by default
     ($res) so that both renderers finish in bounded time. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="64"/>
    <default name="sigma" value="1000"/>
    <integrator type="volpath"/>
    <sensor type="perspective">
        <float name="fov" value="35"/>
        <transform name="to_world"><lookat origin="0, 0.25, 1.1" target="0, 0, 0" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="$res"/><integer name="height" value="$res"/>
            <rfilter type="box"/>
        </film>
    </sensor>
    <emitter type="constant"><rgb name="radiance" value="0.2"/></emitter>
    <shape type="rectangle">
        <transform name="to_world"><scale value="0.3"/><rotate y="1" angle="60"/><rotate x="1" angle="30"/><translate x="0.8" y="0.6" z="0.5"/></transform>
        <emitter type="area"><rgb name="radiance" value="8"/></emitter>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="2"/><rotate x="1" angle="-90"/><translate y="-0.21"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.4, 0.45, 0.5"/></bsdf>
    </shape>
    <shape type="sphere">
        <float name="radius" value="0.2"/>
        <bsdf type="null"/>
        <medium type="homogeneous" name="interior">
            <float name="sigma_t" value="$sigma"/>
            <rgb name="albedo" value="0.999"/>
        </medium>
    </shape>
</scene>
