<?xml version="1.0" encoding="UTF-8"?>
<additional>
    <vType id="agent" length="4.515" width="1.852" maxSpeed="22.2" speedDev="0" maxSpeedLat="10" lcAccelLat="100"/>
</additional>
