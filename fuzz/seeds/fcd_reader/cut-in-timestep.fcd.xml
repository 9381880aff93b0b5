<?xml version="1.0" encoding="UTF-8"?>
<!-- generated on 2026-12-14 03:24:05 by Eclipse SUMO sumo Version 1.15.0
<configuration>
    <input>
        <net-file value="/nets/a.net.xml"/>
    </input>
</configuration>
-->
<fcd-export>
    <timestep time="0.00">
        <vehicle id="v&amp;1" x="1.5" y="-2" angle="90" type="car" speed="3" pos="4" lane="w_in_0" posLat="0.4" signals="8" odometer="0"/>
        <person id="p" x="0" y="0" angle="0" speed="1" pos="2" edge="walk"/>
    </timestep>
    <timestep time="0.10"/>
    <timestep time="0.20">
       