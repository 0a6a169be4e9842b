<?xml version="1.0" encoding="UTF-8"?>
<!-- Written by hand from docs/vendor-contract.md and docs/signals.md (a vendor's view). -->
<fmiModelDescription fmiVersion="2.0" modelName="VendorWalkingUser" guid="{7c3b1f52-8a0e-4d5b-9c61-2f7e0a4b9d13}"
    description="A vendor's walking user in C: S1 circle, raised-cosine speed profile, arm impedance" generationTool="hand-written C" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="VendorWalkingUser" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUstate="false" canSerializeFMUstate="false" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
    <Unit name="rad"><BaseUnit rad="1"/></Unit>
    <Unit name="rad/s"><BaseUnit rad="1" s="-1"/></Unit>
    <Unit name="N"><BaseUnit kg="1" m="1" s="-2"/></Unit>
    <Unit name="N/m"><BaseUnit kg="1" s="-2"/></Unit>
    <Unit name="N.s/m"><BaseUnit kg="1" s="-1"/></Unit>
  </UnitDefinitions>
  <DefaultExperiment startTime="0.0" stopTime="32.0" stepSize="0.001"/>
  <ModelVariables>
    <ScalarVariable name="R" valueReference="0" causality="parameter" variability="fixed" description="Radius of the circular user path"><Real unit="m" start="1.5" min="0.2" max="2.0"/></ScalarVariable>
    <ScalarVariable name="c_x" valueReference="1" causality="parameter" variability="fixed" description="x of the circle centre, floor frame"><Real unit="m" start="2.0" min="0.0" max="4.0"/></ScalarVariable>
    <ScalarVariable name="c_y" valueReference="2" causality="parameter" variability="fixed" description="y of the circle centre, floor frame"><Real unit="m" start="2.0" min="0.0" max="4.0"/></ScalarVariable>
    <ScalarVariable name="phi0" valueReference="3" causality="parameter" variability="fixed" description="Polar angle of the start point about the centre"><Real unit="rad" start="-1.5707963267948966" min="-6.283185307179586" max="6.283185307179586"/></ScalarVariable>
    <ScalarVariable name="path_length" valueReference="4" causality="parameter" variability="fixed" description="Length walked"><Real unit="m" start="20.0" min="0.1" max="1000.0"/></ScalarVariable>
    <ScalarVariable name="v_walk" valueReference="5" causality="parameter" variability="fixed" description="Cruise walking speed"><Real unit="m/s" start="0.8" min="0.0" max="2.5"/></ScalarVariable>
    <ScalarVariable name="t_acc" valueReference="6" causality="parameter" variability="fixed" description="Duration of the raised-cosine speed ramps"><Real unit="s" start="2.0" min="0.0" max="60.0"/></ScalarVariable>
    <ScalarVariable name="t_stand0" valueReference="7" causality="parameter" variability="fixed" description="Time standing still at the start"><Real unit="s" start="1.0" min="0.0" max="3600.0"/></ScalarVariable>
    <ScalarVariable name="hand_reach" valueReference="8" causality="parameter" variability="fixed" description="Hand goal distance ahead of the head"><Real unit="m" start="0.45" min="0.0" max="1.0"/></ScalarVariable>
    <ScalarVariable name="K_arm" valueReference="9" causality="parameter" variability="fixed" description="Arm impedance stiffness"><Real unit="N/m" start="200.0" min="0.0" max="5000.0"/></ScalarVariable>
    <ScalarVariable name="D_arm" valueReference="10" causality="parameter" variability="fixed" description="Arm impedance damping"><Real unit="N.s/m" start="20.0" min="0.0" max="500.0"/></ScalarVariable>
    <ScalarVariable name="F_U_max" valueReference="11" causality="parameter" variability="fixed" description="Largest hand force"><Real unit="N" start="60.0" min="0.0" max="500.0"/></ScalarVariable>
    <ScalarVariable name="held_back_dist" valueReference="12" causality="parameter" variability="fixed" description="Hand-goal-to-handle distance above which the user is held back"><Real unit="m" start="0.15" min="0.001" max="2.0"/></ScalarVariable>
    <ScalarVariable name="x_E_x" valueReference="13" causality="input" variability="continuous" description="Handle position x"><Real unit="m" start="2.45"/></ScalarVariable>
    <ScalarVariable name="x_E_y" valueReference="14" causality="input" variability="continuous" description="Handle position y"><Real unit="m" start="0.5"/></ScalarVariable>
    <ScalarVariable name="v_E_x" valueReference="15" causality="input" variability="continuous" description="Handle velocity x"><Real unit="m/s" start="0.0"/></ScalarVariable>
    <ScalarVariable name="v_E_y" valueReference="16" causality="input" variability="continuous" description="Handle velocity y"><Real unit="m/s" start="0.0"/></ScalarVariable>
    <ScalarVariable name="x_head_x" valueReference="17" causality="output" variability="continuous" description="True head x"><Real unit="m"/></ScalarVariable>
    <ScalarVariable name="x_head_y" valueReference="18" causality="output" variability="continuous" description="True head y"><Real unit="m"/></ScalarVariable>
    <ScalarVariable name="x_head_meas_x" valueReference="19" causality="output" variability="continuous" description="Tracked head x (perfect tracker)"><Real unit="m"/></ScalarVariable>
    <ScalarVariable name="x_head_meas_y" valueReference="20" causality="output" variability="continuous" description="Tracked head y (perfect tracker)"><Real unit="m"/></ScalarVariable>
    <ScalarVariable name="x_hand_goal_x" valueReference="21" causality="output" variability="continuous" description="Hand goal x"><Real unit="m"/></ScalarVariable>
    <ScalarVariable name="x_hand_goal_y" valueReference="22" causality="output" variability="continuous" description="Hand goal y"><Real unit="m"/></ScalarVariable>
    <ScalarVariable name="v_hand_goal_x" valueReference="23" causality="output" variability="continuous" description="Hand goal velocity x"><Real unit="m/s"/></ScalarVariable>
    <ScalarVariable name="v_hand_goal_y" valueReference="24" causality="output" variability="continuous" description="Hand goal velocity y"><Real unit="m/s"/></ScalarVariable>
    <ScalarVariable name="F_U_x" valueReference="25" causality="output" variability="continuous" description="Force of the hand on the handle x"><Real unit="N"/></ScalarVariable>
    <ScalarVariable name="F_U_y" valueReference="26" causality="output" variability="continuous" description="Force of the hand on the handle y"><Real unit="N"/></ScalarVariable>
    <ScalarVariable name="s_walked" valueReference="27" causality="output" variability="continuous" description="Arc length walked"><Real unit="m"/></ScalarVariable>
    <ScalarVariable name="psi" valueReference="28" causality="output" variability="continuous" description="Heading from +x, CCW"><Real unit="rad"/></ScalarVariable>
    <ScalarVariable name="psi_dot" valueReference="29" causality="output" variability="continuous" description="Heading rate"><Real unit="rad/s"/></ScalarVariable>
    <ScalarVariable name="v_walk_now" valueReference="30" causality="output" variability="continuous" description="Walking speed"><Real unit="m/s"/></ScalarVariable>
    <ScalarVariable name="e_hand" valueReference="31" causality="output" variability="continuous" description="|x_hand_goal - x_E|"><Real unit="m"/></ScalarVariable>
    <ScalarVariable name="direction" valueReference="0" causality="parameter" variability="fixed" description="+1 counter-clockwise, -1 clockwise"><Integer start="1" min="-1" max="1"/></ScalarVariable>
    <ScalarVariable name="head_valid" valueReference="0" causality="output" variability="discrete" description="Tracker valid (always true)"><Boolean/></ScalarVariable>
    <ScalarVariable name="walking_done" valueReference="1" causality="output" variability="discrete" description="True once the walk has ended"><Boolean/></ScalarVariable>
    <ScalarVariable name="held_back" valueReference="2" causality="output" variability="discrete" description="e_hand above held_back_dist"><Boolean/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="18" dependencies=""/>
      <Unknown index="19" dependencies=""/>
      <Unknown index="20" dependencies=""/>
      <Unknown index="21" dependencies=""/>
      <Unknown index="22" dependencies=""/>
      <Unknown index="23" dependencies=""/>
      <Unknown index="24" dependencies=""/>
      <Unknown index="25" dependencies=""/>
      <Unknown index="26" dependencies=""/>
      <Unknown index="27" dependencies=""/>
      <Unknown index="28" dependencies=""/>
      <Unknown index="29" dependencies=""/>
      <Unknown index="30" dependencies=""/>
      <Unknown index="31" dependencies=""/>
      <Unknown index="32" dependencies=""/>
      <Unknown index="34" dependencies=""/>
      <Unknown index="35" dependencies=""/>
      <Unknown index="36" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="18" dependencies=""/>
      <Unknown index="19" dependencies=""/>
      <Unknown index="20" dependencies=""/>
      <Unknown index="21" dependencies=""/>
      <Unknown index="22" dependencies=""/>
      <Unknown index="23" dependencies=""/>
      <Unknown index="24" dependencies=""/>
      <Unknown index="25" dependencies=""/>
      <Unknown index="26" dependencies=""/>
      <Unknown index="27" dependencies=""/>
      <Unknown index="28" dependencies=""/>
      <Unknown index="29" dependencies=""/>
      <Unknown index="30" dependencies=""/>
      <Unknown index="31" dependencies=""/>
      <Unknown index="32" dependencies=""/>
      <Unknown index="34" dependencies=""/>
      <Unknown index="35" dependencies=""/>
      <Unknown index="36" dependencies=""/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
