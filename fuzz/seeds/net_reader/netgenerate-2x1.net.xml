<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-15 17:31:34 by Eclipse SUMO netgenerate Version 1.15.0
<configuration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netgenerateConfiguration.xsd">

    <grid_network>
        <grid value="true"/>
        <grid.length value="100"/>
        <grid.x-number value="2"/>
        <grid.y-number value="1"/>
    </grid_network>

    <output>
        <output-file value="fuzz/seeds/net_reader/netgenerate-2x1.net.xml"/>
    </output>

    <building_defaults>
        <default.lanenumber value="2"/>
    </building_defaults>

</configuration>
-->

<net version="1.9" junctionCornerDetail="5" limitTurnSpeed="5.50" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/net_file.xsd">

    <location netOffset="0.00,0.00" convBoundary="0.00,0.00,100.00,0.00" origBoundary="0.00,0.00,100.00,0.00" projParameter="!"/>

    <edge id=":A0_0" function="internal">
        <lane id=":A0_0_0" index="0" speed="3.65" length="4.67" shape="0.00,1.60 -1.20,0.80 -1.60,0.00 -1.20,-0.80 0.00,-1.60"/>
    </edge>
    <edge id=":B0_0" function="internal">
        <lane id=":B0_0_0" index="0" speed="3.65" length="4.67" shape="100.00,-1.60 101.20,-0.80 101.60,0.00 101.20,0.80 100.00,1.60"/>
    </edge>

    <edge id="A0B0" from="A0" to="B0" priority="-1">
        <lane id="A0B0_0" index="0" speed="13.89" length="100.00" shape="0.00,-4.80 100.00,-4.80"/>
        <lane id="A0B0_1" index="1" speed="13.89" length="100.00" shape="0.00,-1.60 100.00,-1.60"/>
    </edge>
    <edge id="B0A0" from="B0" to="A0" priority="-1">
        <lane id="B0A0_0" index="0" speed="13.89" length="100.00" shape="100.00,4.80 0.00,4.80"/>
        <lane id="B0A0_1" index="1" speed="13.89" length="100.00" shape="100.00,1.60 0.00,1.60"/>
    </edge>

    <junction id="A0" type="priority" x="0.00" y="0.00" incLanes="B0A0_0 B0A0_1" intLanes=":A0_0_0" shape="0.00,0.00 0.00,6.40 0.00,0.00">
        <request index="0" response="0" foes="0" cont="0"/>
    </junction>
    <junction id="B0" type="priority" x="100.00" y="0.00" incLanes="A0B0_0 A0B0_1" intLanes=":B0_0_0" shape="100.00,0.00 100.00,-6.40 100.00,0.00">
        <request index="0" response="0" foes="0" cont="0"/>
    </junction>

    <connection from="A0B0" to="B0A0" fromLane="1" toLane="1" via=":B0_0_0" dir="t" state="M"/>
    <connection from="B0A0" to="A0B0" fromLane="1" toLane="1" via=":A0_0_0" dir="t" state="M"/>

    <connection from=":A0_0" to="A0B0" fromLane="0" toLane="1" dir="t" state="M"/>
    <connection from=":B0_0" to="B0A0" fromLane="0" toLane="1" dir="t" state="M"/>

</net>
