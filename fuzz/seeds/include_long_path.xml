<!--z u zFseed: a tree with an include, SubTrees with remapped and literal ports, every built-in
     control and decorator, and a node model. -->
<root BTCPP_format="4" mainReactiveFallback="Main">
  <include path="trees/straigÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿIIIIIIIIIIIIIIIIIIIIIIIIIIIIIIIIIIIIIIIIIIIIIIIIIIIIIIIIIIIIIIIÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿht_line.xml"/>
  <BehaviorTree ID="Main">
    <ReactiveFallback>
      <Sequence>
        <Inverter><IsFlagSet flag="{stalled}"/></Inverter>
        <SubTree ID="Step" clearance="{d_min}" _autoremap="true"/>
      </Sequence>
      <SequenceWithMemory>
        <ForceSuccess><AlwaysFailure/></ForceSuccess>
        <ForceFailure><AlwaysSuccess/></ForceFailure>
      </SequenceWithMemory>
      <ReactiveSequence name="last">
        <Condition ID="IsObstacleTooClose" d_min="0.02" robot_d_min="0.01"/>
        <Action ID="GoalCLF" rate_per_s="1.5"/>
      </ReactiveSequence>
    </ReactiveFallback>
  </BehaviorTree>
  <BehaviorTree ID="Step">
    <Fallback>
      <IsObstacleTooClose d_min="{clearance}"/>
      <GoalCLF/>
    </Fallback>
  </BehaviorTree>
  <TreeNodesModel>
    <Condition ID="IsFlagSeÿÿÿÿt"><input_port name="flag" type="bool"/></Condition>
  </TreeNodesModel>
</root>
