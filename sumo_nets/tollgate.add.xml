<?xml version="1.0" encoding="UTF-8"?>
<additional>
    <vType id="agent" length="4.515" width="1.852" maxSpeed="22.2" speedDev="0" maxSpeedLat="10" lcAccelLat="100"/>
    <poly id="toll_block_eb_toll" type="toll_block" color="255,200,0" fill="0" layer="1" lineWidth="0.20" shape="90.00,-28.00 100.00,-28.00 100.00,0.00 90.00,0.00 90.00,-28.00"/>
    <poly id="toll_block_wb_toll" type="toll_block" color="255,200,0" fill="0" layer="1" lineWidth="0.20" shape="100.00,28.00 90.00,28.00 90.00,0.00 100.00,0.00 100.00,28.00"/>
    <poly id="booth_eb_toll_1" type="booth" color="200,30,30" fill="1" layer="2" shape="90.00,-24.50 100.00,-24.50 100.00,-21.00 90.00,-21.00 90.00,-24.50"/>
    <poly id="booth_eb_toll_3" type="booth" color="200,30,30" fill="1" layer="2" shape="90.00,-17.50 100.00,-17.50 100.00,-14.00 90.00,-14.00 90.00,-17.50"/>
    <poly id="booth_eb_toll_5" type="booth" color="200,30,30" fill="1" layer="2" shape="90.00,-10.50 100.00,-10.50 100.00,-7.00 90.00,-7.00 90.00,-10.50"/>
    <poly id="booth_eb_toll_7" type="booth" color="200,30,30" fill="1" layer="2" shape="90.00,-3.50 100.00,-3.50 100.00,0.00 90.00,0.00 90.00,-3.50"/>
    <poly id="booth_wb_toll_1" type="booth" color="200,30,30" fill="1" layer="2" shape="100.00,24.50 90.00,24.50 90.00,21.00 100.00,21.00 100.00,24.50"/>
    <poly id="booth_wb_toll_3" type="booth" color="200,30,30" fill="1" layer="2" shape="100.00,17.50 90.00,17.50 90.00,14.00 100.00,14.00 100.00,17.50"/>
    <poly id="booth_wb_toll_5" type="booth" color="200,30,30" fill="1" layer="2" shape="100.00,10.50 90.00,10.50 90.00,7.00 100.00,7.00 100.00,10.50"/>
    <poly id="booth_wb_toll_7" type="booth" color="200,30,30" fill="1" layer="2" shape="100.00,3.50 90.00,3.50 90.00,0.00 100.00,0.00 100.00,3.50"/>
</additional>
