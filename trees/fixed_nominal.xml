<?xml version="1.0" encoding="UTF-8"?>
<!--
  Ablation tree: the composed controller with the behavior tree switched off. Every step is
  NominalModeQP (H1 + H2 + H3 at the nominal tolerances, no slack, recovery or detour) plus the
  goal CLF. docs/results.md compares it with trees/formation.xml.
-->
<root BTCPP_format="4" main_tree_to_execute="FixedNominal">
  <BehaviorTree ID="FixedNominal">
    <Sequence name="ControlStep">
      <NominalModeQP/>
      <GoalCLF rate_per_s="0.5"/>
    </Sequence>
  </BehaviorTree>
</root>
