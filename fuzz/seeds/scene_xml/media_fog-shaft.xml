<!-- A light shaft in fog: a point light behind a wall with a square opening; the camera sits in
     the fog (the sensor's medium), which fills a null-bounded box around the whole scene. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <integrator type="volpath">
        <integer name="max_depth" value="8"/>
    </integrator>

    <medium type="homogeneous" id="fog">
        <rgb name="sigma_t" value="0.10, 0.15, 0.22"/>
        <float name="albedo" value="0.9"/>
        <phase type="hg"><float name="g" value="0.3"/></phase>
    </medium>

    <sensor type="perspective">
        <float name="fov" value="50"/>
        <transform name="to_world"><lookat origin="4.5, 2.2, 5.5" target="0, 1.8, -1" up="0, 1, 0"/></transform>
        <ref id="fog"/>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="128"/><integer name="height" value="128"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <emitter type="point">
        <point name="position" x="0" y="4.2" z="-4"/>
        <rgb name="intensity" value="60, 60, 60"/>
    </emitter>

    <!-- The fog volume. -->
    <shape type="cube">
        <transform name="to_world"><scale value="6"/><translate y="3"/></transform>
        <bsdf type="null"/>
        <ref name="interior" id="fog"/>
    </shape>

    <bsdf type="diffuse" id="grey"><rgb name="reflectance" value="0.6, 0.6, 0.6"/></bsdf>

    <shape type="rectangle">
        <transform name="to_world"><scale value="6"/><rotate x="1" angle="-90"/></transform>
        <ref id="grey"/>
    </shape>

    <!-- The wall at z = -2 with an opening x in [-0.4, 0.4], y in [2.6, 3.4]. -->
    <shape type="rectangle">
        <transform name="to_world"><scale x="2.3" y="3"/><translate x="-2.7" y="3" z="-2"/></transform>
        <ref id="grey"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale x="2.3" y="3"/><translate x="2.7" y="3" z="-2"/></transform>
        <ref id="grey"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale x="0.4" y="1.3"/><translate y="1.3" z="-2"/></transform>
        <ref id="grey"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale x="0.4" y="1.3"/><translate y="4.7" z="-2"/></transform>
        <ref id="grey"/>
    </shape>
</scene>
