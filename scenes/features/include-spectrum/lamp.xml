<?xml version="1.0" encoding="utf-8"?>
<!-- Included by materials.xml: a single shape as the root element. -->
<shape version="3.0.0" type="rectangle">
    <transform name="to_world">
        <scale value="0.7"/>
        <rotate x="1" angle="90"/>
        <translate x="0.6" y="3" z="0.8"/>
    </transform>
    <emitter type="area">
        <spectrum name="radiance" filename="lamp.spd"/>
    </emitter>
</shape>
