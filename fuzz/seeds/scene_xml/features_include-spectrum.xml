<?xml version="1.0" encoding="utf-8"?>
<!-- Scene-format features: the materials and lights come from an included file (which includes
     a single-shape file relative to itself), <path> adds the folder the .spd spectra are found
     in, <alias> renames a BSDF, and <spectrum> is given as wavelength:value pairs, as .spd
     files and as uniform values, on reflectances, conductor indices (eta, k) and emitters
     (whose uniform spectra Mitsuba's RGB variants turn into sRGB's equal-energy white). -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="128"/>
    <path value="features/include-spectrum"/>
    <integrator type="path">
        <integer name="max_depth" value="4"/>
    </integrator>
    <sensor type="perspective">
        <float name="fov" value="42"/>
        <transform name="to_world">
            <lookat origin="0, 1.7, 4.2" target="0, 0.5, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="$res"/>
            <integer name="height" value="$res"/>
            <rfilter type="box"/>
            <string name="pixel_format" value="rgb"/>
        </film>
    </sensor>
    <include filename="features/include-spectrum/materials.xml"/>
    <alias id="warm" as="floor-material"/>
    <shape type="rectangle">
        <transform name="to_world">
            <scale value="3"/>
            <rotate x="1" angle="-90"/>
        </transform>
        <ref id="floor-material"/>
    </shape>
    <shape type="sphere">
        <point name="center" value="-0.8, 0.5, 0"/>
        <float name="radius" value="0.5"/>
        <ref id="leaf"/>
    </shape>
    <shape type="sphere">
        <point name="center" value="0.45, 0.55, -0.3"/>
        <float name="radius" value="0.55"/>
        <ref id="spectral-metal"/>
    </shape>
</scene>
