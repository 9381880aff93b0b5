<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-15 17:31:41 by Eclipse SUMO sumo Version 1.15.0
<configuration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/sumoConfiguration.xsd">

    <input>
        <net-file value="/work/wt-reliability/fuzz/seeds/net_reader/netgenerate-2x1.net.xml"/>
        <route-files value="/tmp/seedroutes.xml"/>
    </input>

    <output>
        <fcd-output value="/work/wt-reliability/fuzz/seeds/fcd_reader/sumo-1.15.fcd.xml"/>
        <fcd-output.attributes value="x,y,angle,speed,pos,lane,posLat,acceleration,accelerationLat,signals,odometer"/>
    </output>

    <time>
        <end value="0.6"/>
        <step-length value="0.1"/>
    </time>

    <processing>
        <lateral-resolution value="0.8"/>
    </processing>

    <report>
        <xml-validation value="never"/>
        <no-step-log value="true"/>
    </report>

</configuration>
-->

<fcd-export xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/fcd_file.xsd">
    <timestep time="0.00">
        <vehicle id="v0" x="4.60" y="-4.80" angle="90.00" speed="5.00" pos="4.60" lane="A0B0_0" signals="0" acceleration="0.00" accelerationLat="0.00" odometer="0.00" posLat="0.00"/>
    </timestep>
    <timestep time="0.10">
        <vehicle id="v0" x="5.12" y="-4.80" angle="90.00" speed="5.18" pos="5.12" lane="A0B0_0" signals="0" acceleration="1.75" accelerationLat="0.00" odometer="0.52" posLat="0.00"/>
    </timestep>
    <timestep time="0.20">
        <vehicle id="v0" x="5.65" y="-4.80" angle="90.00" speed="5.37" pos="5.65" lane="A0B0_0" signals="0" acceleration="1.91" accelerationLat="0.00" odometer="1.05" posLat="0.00"/>
        <vehicle id="v1" x="4.60" y="-1.60" angle="90.00" speed="5.00" pos="4.60" lane="A0B0_1" signals="0" acceleration="0.00" accelerationLat="0.00" odometer="0.00" posLat="0.00"/>
    </timestep>
    <timestep time="0.30">
        <vehicle id="v0" x="6.21" y="-4.80" angle="90.00" speed="5.57" pos="6.21" lane="A0B0_0" signals="0" acceleration="2.09" accelerationLat="0.00" odometer="1.61" posLat="0.00"/>
        <vehicle id="v1" x="5.12" y="-1.60" angle="90.00" speed="5.23" pos="5.12" lane="A0B0_1" signals="0" acceleration="2.34" accelerationLat="0.00" odometer="0.52" posLat="0.00"/>
    </timestep>
    <timestep time="0.40">
        <vehicle id="v0" x="6.78" y="-4.80" angle="90.00" speed="5.73" pos="6.78" lane="A0B0_0" signals="0" acceleration="1.58" accelerationLat="0.00" odometer="2.18" posLat="0.00"/>
        <vehicle id="v1" x="5.66" y="-1.60" angle="90.00" speed="5.38" pos="5.66" lane="A0B0_1" signals="0" acceleration="1.44" accelerationLat="0.00" odometer="1.06" posLat="0.00"/>
    </timestep>
    <timestep time="0.50">
        <vehicle id="v0" x="7.37" y="-4.80" angle="90.00" speed="5.89" pos="7.37" lane="A0B0_0" signals="0" acceleration="1.59" accelerationLat="0.00" odometer="2.77" posLat="0.00"/>
        <vehicle id="v1" x="6.22" y="-1.60" angle="90.00" speed="5.62" pos="6.22" lane="A0B0_1" signals="0" acceleration="2.45" accelerationLat="0.00" odometer="1.62" posLat="0.00"/>
    </timestep>
</fcd-export>
