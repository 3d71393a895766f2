<?xml version="1.0" encoding="UTF-8"?>
<!--
  safeform's default mode-selection tree for the composed controller (BehaviorTree.CPP v4 format,
  editable in Groot2; the models option of `safeform tree` prints the node palette).

  It encodes Fig. 2 of the paper with the semantics of Algorithm 1 (docs/composed.md):
  the ModeSelector picks ONE mode per control step (termination, safety, connectivity/deadlock,
  slack, recovery, nominal, in that priority order). A mode action only configures the step:
  which need levels are active (H1 safety is always on), how the formation tolerances eps_ij move,
  and which nominal velocity is used. Guidance then decides what the nominal velocity and the
  CLF aim at: while the straight line to the robot's slot goal crosses an obstacle of its own map
  and the map has a path round it, the path's next waypoint (docs/planning.md); otherwise the slot
  goal, the paper's straight-line law (trees/straight_line.xml keeps only that). KeepRight turns
  that aim to the right while a teammate is on a collision course with it (docs/composed.md). GoalCLF then adds
  the goal CLF, and the controller solves one QP. Every action finishes in the tick that starts it, so plain Fallback/Sequence behave
  like their reactive variants here: every condition is re-checked every step.

  Every threshold is a port: edit a value here (or restructure the tree) without rebuilding.
  Distances are metres, times seconds, rates m/s.
-->
<root BTCPP_format="4" main_tree_to_execute="FormationControl">

  <BehaviorTree ID="FormationControl">
    <Sequence name="ControlStep">
      <UpdatePassedFlag name="PassedCorridor" clearance_m="0.25" hold_time_s="1.0"
                        passed_flag="{passed_flag}"/>
      <Fallback name="ModeSelector">

        <Sequence name="TerminationBranch">
          <IsTerminationReached name="Termination?" goal_tolerance="0.02"/>
          <StopMission/>
        </Sequence>

        <Sequence name="SafetyBranch">
          <IsObstacleTooClose name="ObstacleTooClose?" d_min="0.02" robot_d_min="0.01"/>
          <SafetyQP/>
        </Sequence>

        <Sequence name="ConnectivityBranch">
          <Fallback name="LinkOrDeadlock">
            <IsConnectivityAtRisk name="ConnectivityAtRisk?" horizon_s="1.0" range_margin_m="0.05"
                                  max_silence_s="0.5"/>
            <IsDeadlocked name="Deadlock?" stall_time_s="2.0"/>
          </Fallback>
          <Fallback name="ConnectivityRecovery">
            <Sequence>
              <SafeSeparationPreservesComm name="SafeSeparationPreservesComm?"
                                           comm_range="{comm_range}" margin_m="0.2"/>
              <ConnectivityAwareSeparation/>
            </Sequence>
            <SeparateAndReach/>
          </Fallback>
        </Sequence>

        <Sequence name="SlackBranch">
          <IsObstacleProximityHighOrSlackExceeded name="ObstacleProximityHighOrSlackExceeded?"
                                                  proximity_m="0.2" slack_max="0.02"/>
          <SlackModeQP rate_mps="0.1" slack="{slack}"/>
        </Sequence>

        <Sequence name="RecoveryBranch">
          <IsFlagSet name="PassedFlag" flag="{passed_flag}"/>
          <RecoveryModeQP rate_mps="0.05"/>
        </Sequence>

        <NominalModeQP slack="{slack}"/>

      </Fallback>
      <ForceSuccess name="Guidance">
        <Sequence>
          <IsGoalOccluded name="GoalOccluded?"/>
          <FollowPath name="FollowPath"/>
        </Sequence>
      </ForceSuccess>
      <KeepRight name="KeepRight" range_m="1.0" lookahead_s="5.0" miss_distance_m="0.2" gain_rad="2.0"
                 max_turn_rad="1.0" horizon_s="2.0"/>
      <GoalCLF name="GoalCLF" rate_per_s="0.5"/>
    </Sequence>
  </BehaviorTree>

</root>
