<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="DLPMController" instantiationToken="{b339c7c1-0b71-9920-20fc-261dd145dd10}" description="Double layer planar motor controller: estimation, 4th-order trajectory, PID feedback, feedforward, rigid-body or overactuated commutation with coil switching and a disturbance generator (Ts = 100 us)" author="DLPM co-simulation project" version="0.1.0" generationTool="fmi3 layer 0.1.0 (Rust)" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="DLPMController" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" providesPerElementDependencies="false" canHandleVariableCommunicationStepSize="true" maxOutputDerivativeOrder="0" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" canReturnEarlyAfterIntermediateUpdate="false" hasEventMode="false" providesEvaluateDiscreteStates="false"/>
  <UnitDefinitions>
    <Unit name="m">
      <BaseUnit m="1"/>
    </Unit>
    <Unit name="A">
      <BaseUnit A="1"/>
    </Unit>
    <Unit name="rad">
      <BaseUnit rad="1"/>
    </Unit>
    <Unit name="N">
      <BaseUnit kg="1" m="1" s="-2"/>
    </Unit>
    <Unit name="N.m">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
    <Unit name="N/kg0.5"/>
    <Unit name="Hz">
      <BaseUnit s="-1"/>
    </Unit>
    <Unit name="m/s">
      <BaseUnit m="1" s="-1"/>
    </Unit>
    <Unit name="m/s2">
      <BaseUnit m="1" s="-2"/>
    </Unit>
    <Unit name="m/s3">
      <BaseUnit m="1" s="-3"/>
    </Unit>
    <Unit name="m/s4">
      <BaseUnit m="1" s="-4"/>
    </Unit>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
    <Unit name="kg">
      <BaseUnit kg="1"/>
    </Unit>
    <Unit name="kg.m2">
      <BaseUnit kg="1" m="2"/>
    </Unit>
    <Unit name="N/m">
      <BaseUnit kg="1" s="-2"/>
    </Unit>
    <Unit name="N.s/m">
      <BaseUnit kg="1" s="-1"/>
    </Unit>
    <Unit name="1">
      <BaseUnit/>
    </Unit>
    <Unit name="m.kg0.5"/>
  </UnitDefinitions>
  <TypeDefinitions>
    <Float64Type name="Length" quantity="Length" unit="m"/>
    <Float64Type name="Current" quantity="Current" unit="A"/>
    <Float64Type name="Angle" quantity="Angle" unit="rad"/>
    <Float64Type name="Force" quantity="Force" unit="N"/>
    <Float64Type name="Torque" quantity="Torque" unit="N.m"/>
    <Float64Type name="ModalForce" quantity="ModalForce" unit="N/kg0.5"/>
    <Float64Type name="Frequency" quantity="Frequency" unit="Hz"/>
    <Float64Type name="Velocity" quantity="Velocity" unit="m/s"/>
    <Float64Type name="Acceleration" quantity="Acceleration" unit="m/s2"/>
    <Float64Type name="Jerk" quantity="Jerk" unit="m/s3"/>
    <Float64Type name="Snap" quantity="Snap" unit="m/s4"/>
    <Float64Type name="Time" quantity="Time" unit="s"/>
    <Float64Type name="Mass" quantity="Mass" unit="kg"/>
    <Float64Type name="Inertia" quantity="Inertia" unit="kg.m2"/>
    <Float64Type name="Stiffness" quantity="Stiffness" unit="N/m"/>
    <Float64Type name="Damping" quantity="Damping" unit="N.s/m"/>
    <Float64Type name="Dimensionless" quantity="Dimensionless" unit="1"/>
    <Float64Type name="ModalCoordinate" quantity="ModalCoordinate" unit="m.kg0.5"/>
  </TypeDefinitions>
  <LogCategories>
    <Category name="logStatusWarning" description="Warnings (on unless switched off by fmi3SetDebugLogging)"/>
    <Category name="logStatusError" description="Errors: every refused call and failed step says why (on unless switched off)"/>
    <Category name="logStatusFatal" description="Fatal errors (on unless switched off)"/>
    <Category name="logCalls" description="Every fmi3 function call with its arguments (debug; off unless loggingOn)"/>
    <Category name="logProgress" description="Progress of long work (building coupling tables)"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.0001"/>
  <ModelVariables>
    <Float64 name="time" valueReference="1000000" description="Simulation time" causality="independent" variability="continuous" declaredType="Time"/>
    <Float64 name="y" valueReference="0" description="Interferometer k (1-3 along x, 4-6 along y, 7-9 along z; start: plate levitated at rest at x = y = 0) (k = 1..9)" causality="input" variability="continuous" declaredType="Length" start="0 0 0 0 0 0 0.007958543220431205 0.007958543220431205 0.007958543220431205">
      <Dimension start="9"/>
    </Float64>
    <Float64 name="i" valueReference="9" description="Current demand of amplifier k (k = 1..40)" causality="output" variability="discrete" declaredType="Current" initial="calculated">
      <Dimension start="40"/>
    </Float64>
    <Int32 name="sel" valueReference="49" description="Quadrant (1..4) whose copy of coil k amplifier k drives (k = 1..40)" causality="output" variability="discrete" initial="calculated">
      <Dimension start="40"/>
    </Int32>
    <Float64 name="qhat" valueReference="89" description="Estimated pose: [x (m), y (m), z (m), rotation chi about x (rad), rotation psi about y (rad), rotation zeta about z (rad)]" causality="output" variability="discrete" initial="calculated">
      <Dimension start="6"/>
    </Float64>
    <Float64 name="r" valueReference="95" description="Reference pose: [x (m), y (m), z (m), rotation chi about x (rad), rotation psi about y (rad), rotation zeta about z (rad)]" causality="output" variability="discrete" initial="calculated">
      <Dimension start="6"/>
    </Float64>
    <Float64 name="What" valueReference="101" description="Wrench demand W-hat: [Fx (N), Fy (N), Fz (N), torque about x (N.m), torque about y (N.m), torque about z (N.m)]" causality="output" variability="discrete" initial="calculated">
      <Dimension start="6"/>
    </Float64>
    <Float64 name="Ffhat" valueReference="107" description="Modal force demand F-hat_f of flexible mode k (zero: the controlled modes are demanded zero, the others carry no demand) (k = 1..9)" causality="output" variability="discrete" declaredType="ModalForce" initial="calculated">
      <Dimension start="9"/>
    </Float64>
    <Int32 name="commutation" valueReference="116" description="Commutation: 1 rigid-body, eqs. (5)-(6); 2 overactuated, eqs. (10)-(12) (tunable: a change between steps acts from the next sample on)" causality="parameter" variability="tunable" start="2" initial="exact" min="1" max="2"/>
    <Int32 name="nf_ctrl" valueReference="117" description="Number of flexible modes controlled by the overactuated commutation (S_f)" causality="parameter" variability="fixed" start="4" initial="exact" min="0" max="9"/>
    <Boolean name="ff_oa" valueReference="118" description="Overactuation feedforward -Gamma_d(q) i_d of eq. (13) on (tunable)" causality="parameter" variability="tunable" initial="exact" start="false"/>
    <Float64 name="dist_amp" valueReference="119" description="Disturbance current amplitude (tunable: a change between steps acts from the next sample on)" causality="parameter" variability="tunable" declaredType="Current" start="0" initial="exact" min="0" max="10"/>
    <Float64 name="dist_freq" valueReference="120" description="Disturbance current frequency (tunable)" causality="parameter" variability="tunable" declaredType="Frequency" start="0" initial="exact" min="0" max="5000"/>
    <Int32 name="dist_coil" valueReference="121" description="Amplifier carrying the disturbance, taken out of the commutation (0: none)" causality="parameter" variability="fixed" start="0" initial="exact" min="0" max="40"/>
    <Float64 name="bandwidth" valueReference="122" description="Crossover frequency of the feedback loops" causality="parameter" variability="fixed" declaredType="Frequency" start="9.5" initial="exact" min="0.1" max="500"/>
    <Float64 name="x_ref" valueReference="123" description="Set-point x (start of the move)" causality="parameter" variability="fixed" declaredType="Length" start="0" initial="exact" min="-0.2" max="0.2"/>
    <Float64 name="y_ref" valueReference="124" description="Set-point y" causality="parameter" variability="fixed" declaredType="Length" start="0" initial="exact" min="-0.2" max="0.2"/>
    <Float64 name="z_ref" valueReference="125" description="Set-point z of the centre of mass (default: nominal levitation, 1 mm air gap)" causality="parameter" variability="fixed" declaredType="Length" start="0.007958543220431205" initial="exact" min="0" max="0.05"/>
    <Float64 name="traj_dx" valueReference="126" description="Length of the x move of the fourth-order trajectory (0: standstill)" causality="parameter" variability="fixed" declaredType="Length" start="0" initial="exact" min="-0.4" max="0.4"/>
    <Float64 name="v_max" valueReference="127" description="Trajectory velocity bound" causality="parameter" variability="fixed" declaredType="Velocity" start="0.05" initial="exact" min="0.000001" max="10"/>
    <Float64 name="a_max" valueReference="128" description="Trajectory acceleration bound" causality="parameter" variability="fixed" declaredType="Acceleration" start="1" initial="exact" min="0.000001" max="100"/>
    <Float64 name="j_max" valueReference="129" description="Trajectory jerk bound" causality="parameter" variability="fixed" declaredType="Jerk" start="40" initial="exact" min="0.000001" max="100000"/>
    <Float64 name="s_max" valueReference="130" description="Trajectory snap bound" causality="parameter" variability="fixed" declaredType="Snap" start="4000" initial="exact" min="0.000001" max="100000000"/>
    <Float64 name="t_move" valueReference="131" description="Start time of the move" causality="parameter" variability="fixed" declaredType="Time" start="0.5" initial="exact" min="0" max="10000"/>
    <String name="config" valueReference="132" description="JSON/TOML file overriding any default (empty: defaults)" causality="parameter" variability="fixed" initial="exact">
      <Start value=""/>
    </String>
    <Float64 name="plant_gain" valueReference="133" description="Mass or inertia used by the design of the [x loop (kg), y loop (kg), z loop (kg), rotation chi about x loop (kg.m2), rotation psi about y loop (kg.m2), rotation zeta about z loop (kg.m2)]" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Dimension start="6"/>
    </Float64>
    <Float64 name="kp" valueReference="139" description="Proportional gain of the [x loop (N/m), y loop (N/m), z loop (N/m), rotation chi about x loop (N.m/rad), rotation psi about y loop (N.m/rad), rotation zeta about z loop (N.m/rad)]" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Dimension start="6"/>
    </Float64>
    <Float64 name="ki" valueReference="145" description="Integral gain of the [x loop (N/(m.s)), y loop (N/(m.s)), z loop (N/(m.s)), rotation chi about x loop (N.m/(rad.s)), rotation psi about y loop (N.m/(rad.s)), rotation zeta about z loop (N.m/(rad.s))]" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Dimension start="6"/>
    </Float64>
    <Float64 name="kd" valueReference="151" description="Derivative gain of the [x loop (N.s/m), y loop (N.s/m), z loop (N.s/m), rotation chi about x loop (N.m.s/rad), rotation psi about y loop (N.m.s/rad), rotation zeta about z loop (N.m.s/rad)]" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Dimension start="6"/>
    </Float64>
    <Float64 name="f_p" valueReference="157" description="Pole taming the derivative action of the [x loop, y loop, z loop, rotation chi about x loop, rotation psi about y loop, rotation zeta about z loop]" causality="calculatedParameter" variability="fixed" declaredType="Frequency" initial="calculated">
      <Dimension start="6"/>
    </Float64>
    <Float64 name="f_lp" valueReference="163" description="Corner of the second-order low-pass of the [x loop, y loop, z loop, rotation chi about x loop, rotation psi about y loop, rotation zeta about z loop]" causality="calculatedParameter" variability="fixed" declaredType="Frequency" initial="calculated">
      <Dimension start="6"/>
    </Float64>
    <Float64 name="zeta_lp" valueReference="169" description="Damping ratio of the low-pass of the [x loop, y loop, z loop, rotation chi about x loop, rotation psi about y loop, rotation zeta about z loop]" causality="calculatedParameter" variability="fixed" declaredType="Dimensionless" initial="calculated">
      <Dimension start="6"/>
    </Float64>
    <Float64 name="phase_margin" valueReference="175" description="Phase margin (continuous design) of the [x loop, y loop, z loop, rotation chi about x loop, rotation psi about y loop, rotation zeta about z loop]" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Dimension start="6"/>
    </Float64>
    <Float64 name="Wpred" valueReference="181" description="Wrench the nominal model predicts for the currents i (disturbance included): [Fx (N), Fy (N), Fz (N), torque about x (N.m), torque about y (N.m), torque about z (N.m)]" causality="output" variability="discrete" initial="calculated">
      <Dimension start="6"/>
    </Float64>
    <Float64 name="Ffpred" valueReference="187" description="Modal force of flexible mode k the nominal model predicts for the currents i (disturbance included) (k = 1..9)" causality="output" variability="discrete" declaredType="ModalForce" initial="calculated">
      <Dimension start="9"/>
    </Float64>
    <Float64 name="switch_hysteresis" valueReference="196" description="Switching hysteresis: an amplifier changes coil copy only once the plate is this far past the line where the two copies are equally near (0: plain nearest copy)" causality="parameter" variability="fixed" declaredType="Length" start="0.0005" initial="exact" min="0" max="0.0008"/>
    <Int32 name="nf_est" valueReference="197" description="Number of flexible modes estimated next to the pose from the nine interferometers (0: rigid-body fit; at most 3, the redundant readings)" causality="parameter" variability="fixed" start="2" initial="exact" min="0" max="3"/>
    <Float64 name="qfhat" valueReference="198" description="Estimated modal coordinate of flexible mode k (mass-normalised; zero beyond nf_est) (k = 1..3)" causality="output" variability="discrete" declaredType="ModalCoordinate" initial="calculated">
      <Dimension start="3"/>
    </Float64>
    <Float64 name="modal_damping" valueReference="201" description="Damping ratio added to the estimated flexible modes 1..min(nf_est, nf_ctrl) by modal feedback through the overactuated commutation (0: off, the paper&apos;s controller; tunable)" causality="parameter" variability="tunable" declaredType="Dimensionless" start="0" initial="exact" min="0" max="1"/>
    <Float64 name="offset_meas" valueReference="202" description="Measured metrology offset (the plant&apos;s eddy-current reading offset_meas: the metrology frame&apos;s pose in the stator frame), which moves the commutation pose; 0 = not connected: [x (m), y (m), z (m), rotation chi about x (rad), rotation psi about y (rad), rotation zeta about z (rad)]" causality="input" variability="continuous" start="0 0 0 0 0 0">
      <Dimension start="6"/>
    </Float64>
    <Float64 name="offset_filter" valueReference="208" description="Time constant of the first-order low-pass on offset_meas (0: the raw reading)" causality="parameter" variability="fixed" declaredType="Time" start="10" initial="exact" min="0" max="100"/>
    <Int32 name="comm_delay" valueReference="209" description="Samples of delay the master&apos;s communication order adds between these outputs and the plant, which the delay compensation (feedforward lead, pose prediction, modal-damping phase) includes: 1 for a Jacobi master (outputs at t_k reach the plant at t_k+1: the project&apos;s master, fmpy&apos;s SSP runner), 0 when the controller steps first and the plant gets its currents in the same step (the container DLPMSystem.fmu sets 0)" causality="parameter" variability="fixed" start="1" initial="exact" min="0" max="10"/>
    <Float64 name="amplifier_bandwidth" valueReference="210" description="Bandwidth of the amplifiers&apos; current loop (first order) that the delay compensation includes (its time constant adds to the lead); 0 = ideal amplifiers, the nominal model&apos;s" causality="parameter" variability="fixed" declaredType="Frequency" start="0" initial="exact" min="0" max="1000000"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="9"/>
    <Output valueReference="49"/>
    <Output valueReference="89"/>
    <Output valueReference="95"/>
    <Output valueReference="101"/>
    <Output valueReference="107"/>
    <Output valueReference="181"/>
    <Output valueReference="187"/>
    <Output valueReference="198"/>
    <InitialUnknown valueReference="9"/>
    <InitialUnknown valueReference="49"/>
    <InitialUnknown valueReference="89"/>
    <InitialUnknown valueReference="95"/>
    <InitialUnknown valueReference="101"/>
    <InitialUnknown valueReference="107"/>
    <InitialUnknown valueReference="133"/>
    <InitialUnknown valueReference="139"/>
    <InitialUnknown valueReference="145"/>
    <InitialUnknown valueReference="151"/>
    <InitialUnknown valueReference="157"/>
    <InitialUnknown valueReference="163"/>
    <InitialUnknown valueReference="169"/>
    <InitialUnknown valueReference="175"/>
    <InitialUnknown valueReference="181"/>
    <InitialUnknown valueReference="187"/>
    <InitialUnknown valueReference="198"/>
  </ModelStructure>
</fmiModelDescription>
