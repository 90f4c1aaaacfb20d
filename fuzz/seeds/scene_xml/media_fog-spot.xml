<!-- A spot light's beam in fog: the spot shines down at the floor, the camera sits in the fog
     outside the cone. The fog fills a null-bounded box; the sensor references it. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <integrator type="volpath"><integer name="max_depth" value="6"/></integrator>
    <medium type="homogeneous" id="fog">
        <rgb name="sigma_t" value="0.12, 0.16, 0.24"/>
        <float name="albedo" value="0.85"/>
        <phase type="hg"><float name="g" value="0.5"/></phase>
    </medium>
    <sensor type="perspective">
        <float name="fov" value="55"/>
        <transform name="to_world"><lookat origin="3.5, 2, 5" target="0, 1.5, 0" up="0, 1, 0"/></transform>
        <ref id="fog"/>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="96"/><integer name="height" value="96"/>
            <rfilter type="box"/>
        </film>
    </sensor>
    <emitter type="spot">
        <transform name="to_world"><lookat origin="-0.5, 4, -0.5" target="0.3, 0, 0.3" up="0, 0, 1"/></transform>
        <rgb name="intensity" value="40, 40, 40"/>
        <float name="cutoff_angle" value="18"/>
        <float name="beam_width" value="12"/>
    </emitter>
    <shape type="cube">
        <transform name="to_world"><scale value="6"/><translate y="3"/></transform>
        <bsdf type="null"/>
        <ref name="interior" id="fog"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="6"/><rotate x="1" angle="-90"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.6"/></bsdf>
    </shape>
</scene>
