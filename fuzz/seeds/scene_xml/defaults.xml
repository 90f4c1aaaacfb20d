<scene version="3.0.0">
<default name="spp" value="4"/>
<integrator type="path"><integer name="max_depth" value="$spp"/></integrator>
<sensor type="perspective"><float name="fov" value="45"/>
<transform name="to_world"><lookat origin="0,0,5" target="0,0,0" up="0,1,0"/></transform>
<film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="6"/>
<integer name="crop_offset_x" value="1"/><integer name="crop_width" value="3"/></film>
<sampler type="independent"><integer name="sample_count" value="$spp"/></sampler></sensor>
<bsdf type="roughconductor" id="m"><float name="alpha" value="0.2"/></bsdf>
<shape type="rectangle"><ref id="m"/><transform name="to_world"><scale value="2"/>
<rotate x="1" angle="90"/><translate value="0 1 0"/></transform>
<emitter type="area"><rgb name="radiance" value="1, 2, 3"/></emitter></shape>
<shape type="ply"><string name="filename" value="meshes/quad.ply"/></shape>
<emitter type="constant"><spectrum name="radiance" value="400:1, 700:2"/></emitter>
</scene>