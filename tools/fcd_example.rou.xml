<routes>
  <route id="east" edges="eb_in eb_taper3 eb_taper2 eb_neck eb_widen2 eb_widen3 eb_out"/>
  <route id="west" edges="wb_in wb_taper3 wb_taper2 wb_neck wb_widen2 wb_widen3 wb_out"/>
  <flow id="e" route="east" type="agent" begin="0" end="30" vehsPerHour="3600" departLane="random" departSpeed="max"/>
  <flow id="w" route="west" type="agent" begin="0" end="30" vehsPerHour="2400" departLane="random" departSpeed="max"/>
</routes>
