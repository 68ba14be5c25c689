<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="DLPMPlant" instantiationToken="{8d76d591-3fe4-7d9a-1a3c-b22249ec468c}" description="Double layer planar motor plant: 160 coils (40 amplifiers), 281-magnet flexible plate, 9+25 interferometers. Outputs at the end of each step; inputs held over it (zero-order hold)." author="DLPM co-simulation project" version="0.1.0" generationTool="fmi3 layer 0.1.0 (Rust)" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="DLPMPlant" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" providesPerElementDependencies="false" canHandleVariableCommunicationStepSize="true" maxOutputDerivativeOrder="0" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" canReturnEarlyAfterIntermediateUpdate="false" hasEventMode="false" providesEvaluateDiscreteStates="false"/>
  <UnitDefinitions>
    <Unit name="A">
      <BaseUnit A="1"/>
    </Unit>
    <Unit name="m">
      <BaseUnit m="1"/>
    </Unit>
    <Unit name="rad">
      <BaseUnit rad="1"/>
    </Unit>
    <Unit name="m.kg0.5"/>
    <Unit name="N">
      <BaseUnit kg="1" m="1" s="-2"/>
    </Unit>
    <Unit name="N.m">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
    <Unit name="N/kg0.5"/>
    <Unit name="1">
      <BaseUnit/>
    </Unit>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <Float64Type name="Current" quantity="Current" unit="A"/>
    <Float64Type name="Length" quantity="Length" unit="m"/>
    <Float64Type name="Angle" quantity="Angle" unit="rad"/>
    <Float64Type name="ModalCoordinate" quantity="ModalCoordinate" unit="m.kg0.5"/>
    <Float64Type name="Force" quantity="Force" unit="N"/>
    <Float64Type name="Torque" quantity="Torque" unit="N.m"/>
    <Float64Type name="ModalForce" quantity="ModalForce" unit="N/kg0.5"/>
    <Float64Type name="Dimensionless" quantity="Dimensionless" unit="1"/>
    <Float64Type name="Time" quantity="Time" unit="s"/>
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
    <Float64 name="i" valueReference="0" description="Current of amplifier k, held over the step (k = 1..40)" causality="input" variability="continuous" declaredType="Current" start="0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0" min="-10" max="10">
      <Dimension start="40"/>
    </Float64>
    <Int32 name="sel" valueReference="40" description="Quadrant (1..4) whose copy of coil k amplifier k drives (the controller&apos;s switching output); 0 = amplifier disconnected (k = 1..40)" causality="input" variability="discrete" start="1 1 2 2 1 1 2 2 1 1 2 2 4 4 3 3 4 4 3 3 1 1 4 4 1 1 4 4 1 1 3 3 2 2 3 3 2 2 3 3" min="0" max="4">
      <Dimension start="40"/>
    </Int32>
    <Float64 name="y" valueReference="80" description="Interferometer k (1-3 along x, 4-6 along y, 7-9 along z), with white noise drawn once per 0.1 ms sample (sample floor(t / 0.1 ms)): the reading at a time is the same whatever steps, retries or restores led there (k = 1..9)" causality="output" variability="continuous" declaredType="Length" initial="calculated">
      <Dimension start="9"/>
    </Float64>
    <Float64 name="zaux" valueReference="89" description="Auxiliary z interferometer k of the 5x5 grid over the top mirror, with the noise of y (per 0.1 ms sample) (k = 1..25)" causality="output" variability="continuous" declaredType="Length" initial="calculated">
      <Dimension start="25"/>
    </Float64>
    <Float64 name="q" valueReference="114" description="True pose of the plate&apos;s centre of mass in the stator frame: [x (m), y (m), z (m), rotation chi about x (rad), rotation psi about y (rad), rotation zeta about z (rad)]" causality="output" variability="continuous" initial="calculated">
      <Dimension start="6"/>
    </Float64>
    <Float64 name="qf" valueReference="120" description="Modal coordinate of flexible mode k (mass-normalised) (k = 1..9)" causality="output" variability="continuous" declaredType="ModalCoordinate" initial="calculated">
      <Dimension start="9"/>
    </Float64>
    <Float64 name="W" valueReference="129" description="True wrench from the coils about the centre of mass: [Fx (N), Fy (N), Fz (N), torque about x (N.m), torque about y (N.m), torque about z (N.m)]" causality="output" variability="continuous" initial="calculated">
      <Dimension start="6"/>
    </Float64>
    <Float64 name="Ff" valueReference="135" description="True modal force on flexible mode k, eq. (9) (k = 1..9)" causality="output" variability="continuous" declaredType="ModalForce" initial="calculated">
      <Dimension start="9"/>
    </Float64>
    <Float64 name="gap" valueReference="144" description="Smallest air gap between the magnets and the coil array top" causality="output" variability="continuous" declaredType="Length" initial="calculated"/>
    <Float64 name="x0" valueReference="145" description="Initial x of the centre of mass" causality="parameter" variability="fixed" declaredType="Length" start="0" initial="exact" min="-0.2" max="0.2"/>
    <Float64 name="y0" valueReference="146" description="Initial y of the centre of mass" causality="parameter" variability="fixed" declaredType="Length" start="0" initial="exact" min="-0.2" max="0.2"/>
    <Float64 name="z0" valueReference="147" description="Initial z of the centre of mass" causality="parameter" variability="fixed" declaredType="Length" start="0.007958543220431205" initial="exact" min="0" max="0.05"/>
    <Int32 name="seed" valueReference="148" description="Seed of the measurement noise and of the manufacturing scatter" causality="parameter" variability="fixed" start="1" initial="exact"/>
    <Float64 name="noise_lifm" valueReference="149" description="Interferometer white noise (y, zaux), RMS per 0.1 ms sample" causality="parameter" variability="fixed" declaredType="Length" start="0.0000000003" initial="exact" min="0" max="0.000001"/>
    <Float64 name="zeta" valueReference="150" description="Modal damping ratio of the flexible modes" causality="parameter" variability="fixed" declaredType="Dimensionless" start="0.01" initial="exact" min="0" max="1"/>
    <Boolean name="realism" valueReference="151" description="Differences between plant and controller model on (docs/design.md §3.7: magnet scatter, metrology offset, plate modulus and corner mass, amplifier bandwidth, multiplexer dead time); false = the nominal model, exactly the controller&apos;s" causality="parameter" variability="fixed" initial="exact" start="false"/>
    <String name="config" valueReference="152" description="JSON/TOML file overriding any default (empty: defaults)" causality="parameter" variability="fixed" initial="exact">
      <Start value=""/>
    </String>
    <Float64 name="realism_scale" valueReference="153" description="Factor on every magnitude of the realism (docs/design.md §3.7: magnet scatter sigmas, metrology offset, modulus error, corner mass, amplifier lag time constant, multiplexer dead time, metrology frame sway), applied after the config file; 0 = the nominal plant, 1 = as configured" causality="parameter" variability="fixed" declaredType="Dimensionless" start="1" initial="exact" min="0" max="100"/>
    <Float64 name="offset_meas" valueReference="154" description="Eddy-current reading of the metrology frame&apos;s pose in the stator frame (the metrology offset; the controller&apos;s offset_meas), with noise (drawn per 0.1 ms sample) and quantised (config key offset_sensor): [x (m), y (m), z (m), rotation chi about x (rad), rotation psi about y (rad), rotation zeta about z (rad)]" causality="output" variability="continuous" initial="calculated">
      <Dimension start="6"/>
    </Float64>
    <Float64 name="qm" valueReference="160" description="True pose of the plate&apos;s centre of mass in the metrology frame (q through the metrology offset: the frame of y, of the controller&apos;s estimate and of its reference): [x (m), y (m), z (m), rotation chi about x (rad), rotation psi about y (rad), rotation zeta about z (rad)]" causality="output" variability="continuous" initial="calculated">
      <Dimension start="6"/>
    </Float64>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="80"/>
    <Output valueReference="89"/>
    <Output valueReference="114"/>
    <Output valueReference="120"/>
    <Output valueReference="129"/>
    <Output valueReference="135"/>
    <Output valueReference="144"/>
    <Output valueReference="154"/>
    <Output valueReference="160"/>
    <InitialUnknown valueReference="80"/>
    <InitialUnknown valueReference="89"/>
    <InitialUnknown valueReference="114"/>
    <InitialUnknown valueReference="120"/>
    <InitialUnknown valueReference="129"/>
    <InitialUnknown valueReference="135"/>
    <InitialUnknown valueReference="144"/>
    <InitialUnknown valueReference="154"/>
    <InitialUnknown valueReference="160"/>
  </ModelStructure>
</fmiModelDescription>
