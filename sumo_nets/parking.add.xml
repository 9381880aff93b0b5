<?xml version="1.0" encoding="UTF-8"?>
<additional>
    <vType id="agent" length="4.515" width="1.852" maxSpeed="22.2" speedDev="0" maxSpeedLat="10" lcAccelLat="100"/>
    <poly id="space_n0" type="parking_space" color="255,255,255" fill="0" layer="1" lineWidth="0.20" shape="25.00,11.50 25.00,3.50 28.50,3.50 28.50,11.50 25.00,11.50"/>
    <poly id="space_n1" type="parking_space" color="255,255,255" fill="0" layer="1" lineWidth="0.20" shape="28.50,11.50 28.50,3.50 32.00,3.50 32.00,11.50 28.50,11.50"/>
    <poly id="space_n2" type="parking_space" color="255,255,255" fill="0" layer="1" lineWidth="0.20" shape="32.00,11.50 32.00,3.50 35.50,3.50 35.50,11.50 32.00,11.50"/>
    <poly id="space_n3" type="parking_space" color="255,255,255" fill="0" layer="1" lineWidth="0.20" shape="35.50,11.50 35.50,3.50 39.00,3.50 39.00,11.50 35.50,11.50"/>
    <poly id="space_s0" type="parking_space" color="255,255,255" fill="0" layer="1" lineWidth="0.20" shape="28.50,-11.50 28.50,-3.50 25.00,-3.50 25.00,-11.50 28.50,-11.50"/>
    <poly id="space_s1" type="parking_space" color="255,255,255" fill="0" layer="1" lineWidth="0.20" shape="32.00,-11.50 32.00,-3.50 28.50,-3.50 28.50,-11.50 32.00,-11.50"/>
    <poly id="space_s2" type="parking_space" color="255,255,255" fill="0" layer="1" lineWidth="0.20" shape="35.50,-11.50 35.50,-3.50 32.00,-3.50 32.00,-11.50 35.50,-11.50"/>
    <poly id="space_s3" type="parking_space" color="255,255,255" fill="0" layer="1" lineWidth="0.20" shape="39.00,-11.50 39.00,-3.50 35.50,-3.50 35.50,-11.50 39.00,-11.50"/>
</additional>
