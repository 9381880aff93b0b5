<?xml version="1.0"?>
<net version="1.9">
    <location netOffset="0.00,0.00"/>
    <edge id=":j_0" function="internal">
        <lane id=":j_0_0" index="0" speed="10" length="2.00" shape="9,0 11,0"/>
    </edge>
    <edge id="a" from="x" to="j" priority="-1">
        <lane id="a_1" index="1" speed="13.9" length="10" width="3.50" shape="0,1.75 10,1.75" disallow="all"/>
        <lane id="a_0" index="0" speed="13.9" length="10" width="3.50" shape="0,-1.75 10,-1.75"/>
    </edge>
    <edge id="b" from="j" to="y">
        <lane id="b_0" index="0" speed="13.9" length="10" shape="10,0 20,0"/>
    </edge>
    <junction id="j" type="priority" x="10" y="0" shape="9,-3 11,-3 11,3 9,3"/>
    <connection from="a" to="b" fromLane="0" toLane="0" via=":j_0_0" dir="s" state="M"/>
    <connection from=":j_0" to="b" fromLane="0" toLane="0" dir="s" state="M"/>
</net>