<?xml version="1.0" encoding="utf-8"?>
<!-- Included by ../include-spectrum.xml. -->
<scene version="3.0.0">
    <!-- warm.spd is found through the including scene's <path>. -->
    <bsdf type="diffuse" id="warm">
        <spectrum name="reflectance" filename="warm.spd"/>
    </bsdf>
    <bsdf type="diffuse" id="leaf">
        <spectrum name="reflectance" value="400:0.05, 450:0.06, 500:0.12, 530:0.45, 560:0.5, 600:0.2, 650:0.08, 700:0.4"/>
    </bsdf>
    <bsdf type="roughconductor" id="spectral-metal">
        <float name="alpha" value="0.15"/>
        <spectrum name="eta" value="400:1.45, 500:0.95, 600:0.25, 700:0.16"/>
        <spectrum name="k" value="400:1.95, 500:1.85, 600:2.95, 700:3.9"/>
    </bsdf>
    <!-- Relative to this file's folder. -->
    <include filename="lamp.xml"/>
    <emitter type="constant">
        <spectrum name="radiance" value="0.12"/>
    </emitter>
</scene>
