<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="DLPMController" guid="{2e96ee9c-126c-00cf-b214-c0ac89e5e955}" description="Double layer planar motor controller: estimation, 4th-order trajectory, PID feedback, feedforward, rigid-body or overactuated commutation with coil switching and a disturbance generator (Ts = 100 us)" author="DLPM co-simulation project" version="0.1.0" generationTool="fmi2 layer 0.1.0 (Rust)" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="DLPMController" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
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
    <SimpleType name="Length">
      <Real quantity="Length" unit="m"/>
    </SimpleType>
    <SimpleType name="Current">
      <Real quantity="Current" unit="A"/>
    </SimpleType>
    <SimpleType name="Angle">
      <Real quantity="Angle" unit="rad"/>
    </SimpleType>
    <SimpleType name="Force">
      <Real quantity="Force" unit="N"/>
    </SimpleType>
    <SimpleType name="Torque">
      <Real quantity="Torque" unit="N.m"/>
    </SimpleType>
    <SimpleType name="ModalForce">
      <Real quantity="ModalForce" unit="N/kg0.5"/>
    </SimpleType>
    <SimpleType name="Frequency">
      <Real quantity="Frequency" unit="Hz"/>
    </SimpleType>
    <SimpleType name="Velocity">
      <Real quantity="Velocity" unit="m/s"/>
    </SimpleType>
    <SimpleType name="Acceleration">
      <Real quantity="Acceleration" unit="m/s2"/>
    </SimpleType>
    <SimpleType name="Jerk">
      <Real quantity="Jerk" unit="m/s3"/>
    </SimpleType>
    <SimpleType name="Snap">
      <Real quantity="Snap" unit="m/s4"/>
    </SimpleType>
    <SimpleType name="Time">
      <Real quantity="Time" unit="s"/>
    </SimpleType>
    <SimpleType name="Mass">
      <Real quantity="Mass" unit="kg"/>
    </SimpleType>
    <SimpleType name="Inertia">
      <Real quantity="Inertia" unit="kg.m2"/>
    </SimpleType>
    <SimpleType name="Stiffness">
      <Real quantity="Stiffness" unit="N/m"/>
    </SimpleType>
    <SimpleType name="Damping">
      <Real quantity="Damping" unit="N.s/m"/>
    </SimpleType>
    <SimpleType name="Dimensionless">
      <Real quantity="Dimensionless" unit="1"/>
    </SimpleType>
    <SimpleType name="ModalCoordinate">
      <Real quantity="ModalCoordinate" unit="m.kg0.5"/>
    </SimpleType>
    <SimpleType name="Integer [1, 2]">
      <Integer min="1" max="2"/>
    </SimpleType>
    <SimpleType name="Integer [0, 9]">
      <Integer min="0" max="9"/>
    </SimpleType>
    <SimpleType name="Current [0, 10]">
      <Real quantity="Current" unit="A" min="0" max="10"/>
    </SimpleType>
    <SimpleType name="Frequency [0, 5000]">
      <Real quantity="Frequency" unit="Hz" min="0" max="5000"/>
    </SimpleType>
    <SimpleType name="Integer [0, 40]">
      <Integer min="0" max="40"/>
    </SimpleType>
    <SimpleType name="Frequency [0.1, 500]">
      <Real quantity="Frequency" unit="Hz" min="0.1" max="500"/>
    </SimpleType>
    <SimpleType name="Length [-0.2, 0.2]">
      <Real quantity="Length" unit="m" min="-0.2" max="0.2"/>
    </SimpleType>
    <SimpleType name="Length [0, 0.05]">
      <Real quantity="Length" unit="m" min="0" max="0.05"/>
    </SimpleType>
    <SimpleType name="Length [-0.4, 0.4]">
      <Real quantity="Length" unit="m" min="-0.4" max="0.4"/>
    </SimpleType>
    <SimpleType name="Velocity [0.000001, 10]">
      <Real quantity="Velocity" unit="m/s" min="0.000001" max="10"/>
    </SimpleType>
    <SimpleType name="Acceleration [0.000001, 100]">
      <Real quantity="Acceleration" unit="m/s2" min="0.000001" max="100"/>
    </SimpleType>
    <SimpleType name="Jerk [0.000001, 100000]">
      <Real quantity="Jerk" unit="m/s3" min="0.000001" max="100000"/>
    </SimpleType>
    <SimpleType name="Snap [0.000001, 100000000]">
      <Real quantity="Snap" unit="m/s4" min="0.000001" max="100000000"/>
    </SimpleType>
    <SimpleType name="Time [0, 10000]">
      <Real quantity="Time" unit="s" min="0" max="10000"/>
    </SimpleType>
    <SimpleType name="Length [0, 0.0008]">
      <Real quantity="Length" unit="m" min="0" max="0.0008"/>
    </SimpleType>
    <SimpleType name="Integer [0, 3]">
      <Integer min="0" max="3"/>
    </SimpleType>
    <SimpleType name="Dimensionless [0, 1]">
      <Real quantity="Dimensionless" unit="1" min="0" max="1"/>
    </SimpleType>
    <SimpleType name="Time [0, 100]">
      <Real quantity="Time" unit="s" min="0" max="100"/>
    </SimpleType>
    <SimpleType name="Integer [0, 10]">
      <Integer min="0" max="10"/>
    </SimpleType>
    <SimpleType name="Frequency [0, 1000000]">
      <Real quantity="Frequency" unit="Hz" min="0" max="1000000"/>
    </SimpleType>
  </TypeDefinitions>
  <LogCategories>
    <Category name="logStatusWarning" description="Warnings (on unless switched off by fmi2SetDebugLogging)"/>
    <Category name="logStatusError" description="Errors: every refused call and failed step says why (on unless switched off)"/>
    <Category name="logStatusFatal" description="Fatal errors (on unless switched off)"/>
    <Category name="logCalls" description="Every fmi2 function call with its arguments (debug; off unless loggingOn)"/>
    <Category name="logProgress" description="Progress of long work (building coupling tables)"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.0001"/>
  <ModelVariables>
    <ScalarVariable name="y[1]" valueReference="0" description="Interferometer 1 (1-3 along x, 4-6 along y, 7-9 along z; start: plate levitated at rest at x = y = 0)" causality="input" variability="continuous">
      <Real declaredType="Length" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="y[2]" valueReference="1" description="Interferometer 2 (1-3 along x, 4-6 along y, 7-9 along z; start: plate levitated at rest at x = y = 0)" causality="input" variability="continuous">
      <Real declaredType="Length" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="y[3]" valueReference="2" description="Interferometer 3 (1-3 along x, 4-6 along y, 7-9 along z; start: plate levitated at rest at x = y = 0)" causality="input" variability="continuous">
      <Real declaredType="Length" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="y[4]" valueReference="3" description="Interferometer 4 (1-3 along x, 4-6 along y, 7-9 along z; start: plate levitated at rest at x = y = 0)" causality="input" variability="continuous">
      <Real declaredType="Length" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="y[5]" valueReference="4" description="Interferometer 5 (1-3 along x, 4-6 along y, 7-9 along z; start: plate levitated at rest at x = y = 0)" causality="input" variability="continuous">
      <Real declaredType="Length" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="y[6]" valueReference="5" description="Interferometer 6 (1-3 along x, 4-6 along y, 7-9 along z; start: plate levitated at rest at x = y = 0)" causality="input" variability="continuous">
      <Real declaredType="Length" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="y[7]" valueReference="6" description="Interferometer 7 (1-3 along x, 4-6 along y, 7-9 along z; start: plate levitated at rest at x = y = 0)" causality="input" variability="continuous">
      <Real declaredType="Length" start="0.007958543220431205"/>
    </ScalarVariable>
    <ScalarVariable name="y[8]" valueReference="7" description="Interferometer 8 (1-3 along x, 4-6 along y, 7-9 along z; start: plate levitated at rest at x = y = 0)" causality="input" variability="continuous">
      <Real declaredType="Length" start="0.007958543220431205"/>
    </ScalarVariable>
    <ScalarVariable name="y[9]" valueReference="8" description="Interferometer 9 (1-3 along x, 4-6 along y, 7-9 along z; start: plate levitated at rest at x = y = 0)" causality="input" variability="continuous">
      <Real declaredType="Length" start="0.007958543220431205"/>
    </ScalarVariable>
    <ScalarVariable name="i[1]" valueReference="9" description="Current demand of amplifier 1" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Current"/>
    </ScalarVariable>
    <ScalarVariable name="i[2]" valueReference="10" description="Current demand of amplifier 2" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Current"/>
    </ScalarVariable>
    <ScalarVariable name="i[3]" valueReference="11" description="Current demand of amplifier 3" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Current"/>
    </ScalarVariable>
    <ScalarVariable name="i[4]" valueReference="12" description="Current demand of amplifier 4" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Current"/>
    </ScalarVariable>
    <ScalarVariable name="i[5]" valueReference="13" description="Current demand of amplifier 5" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Current"/>
    </ScalarVariable>
    <ScalarVariable name="i[6]" valueReference="14" description="Current demand of amplifier 6" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Current"/>
    </ScalarVariable>
    <ScalarVariable name="i[7]" valueReference="15" description="Current demand of amplifier 7" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Current"/>
    </ScalarVariable>
    <ScalarVariable name="i[8]" valueReference="16" description="Current demand of amplifier 8" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Current"/>
    </ScalarVariable>
    <ScalarVariable name="i[9]" valueReference="17" description="Current demand of amplifier 9" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Current"/>
    </ScalarVariable>
    <ScalarVariable name="i[10]" valueReference="18" description="Current demand of amplifier 10" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Current"/>
    </ScalarVariable>
    <ScalarVariable name="i[11]" valueReference="19" description="Current demand of amplifier 11" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Current"/>
    </ScalarVariable>
    <ScalarVariable name="i[12]" valueReference="20" description="Current demand of amplifier 12" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Current"/>
    </ScalarVariable>
    <ScalarVariable name="i[13]" valueReference="21" description="Current demand of amplifier 13" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Current"/>
    </ScalarVariable>
    <ScalarVariable name="i[14]" valueReference="22" description="Current demand of amplifier 14" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Current"/>
    </ScalarVariable>
    <ScalarVariable name="i[15]" valueReference="23" description="Current demand of amplifier 15" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Current"/>
    </ScalarVariable>
    <ScalarVariable name="i[16]" valueReference="24" description="Current demand of amplifier 16" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Current"/>
    </ScalarVariable>
    <ScalarVariable name="i[17]" valueReference="25" description="Current demand of amplifier 17" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Current"/>
    </ScalarVariable>
    <ScalarVariable name="i[18]" valueReference="26" description="Current demand of amplifier 18" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Current"/>
    </ScalarVariable>
    <ScalarVariable name="i[19]" valueReference="27" description="Current demand of amplifier 19" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Current"/>
    </ScalarVariable>
    <ScalarVariable name="i[20]" valueReference="28" description="Current demand of amplifier 20" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Current"/>
    </ScalarVariable>
    <ScalarVariable name="i[21]" valueReference="29" description="Current demand of amplifier 21" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Current"/>
    </ScalarVariable>
    <ScalarVariable name="i[22]" valueReference="30" description="Current demand of amplifier 22" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Current"/>
    </ScalarVariable>
    <ScalarVariable name="i[23]" valueReference="31" description="Current demand of amplifier 23" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Current"/>
    </ScalarVariable>
    <ScalarVariable name="i[24]" valueReference="32" description="Current demand of amplifier 24" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Current"/>
    </ScalarVariable>
    <ScalarVariable name="i[25]" valueReference="33" description="Current demand of amplifier 25" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Current"/>
    </ScalarVariable>
    <ScalarVariable name="i[26]" valueReference="34" description="Current demand of amplifier 26" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Current"/>
    </ScalarVariable>
    <ScalarVariable name="i[27]" valueReference="35" description="Current demand of amplifier 27" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Current"/>
    </ScalarVariable>
    <ScalarVariable name="i[28]" valueReference="36" description="Current demand of amplifier 28" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Current"/>
    </ScalarVariable>
    <ScalarVariable name="i[29]" valueReference="37" description="Current demand of amplifier 29" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Current"/>
    </ScalarVariable>
    <ScalarVariable name="i[30]" valueReference="38" description="Current demand of amplifier 30" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Current"/>
    </ScalarVariable>
    <ScalarVariable name="i[31]" valueReference="39" description="Current demand of amplifier 31" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Current"/>
    </ScalarVariable>
    <ScalarVariable name="i[32]" valueReference="40" description="Current demand of amplifier 32" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Current"/>
    </ScalarVariable>
    <ScalarVariable name="i[33]" valueReference="41" description="Current demand of amplifier 33" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Current"/>
    </ScalarVariable>
    <ScalarVariable name="i[34]" valueReference="42" description="Current demand of amplifier 34" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Current"/>
    </ScalarVariable>
    <ScalarVariable name="i[35]" valueReference="43" description="Current demand of amplifier 35" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Current"/>
    </ScalarVariable>
    <ScalarVariable name="i[36]" valueReference="44" description="Current demand of amplifier 36" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Current"/>
    </ScalarVariable>
    <ScalarVariable name="i[37]" valueReference="45" description="Current demand of amplifier 37" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Current"/>
    </ScalarVariable>
    <ScalarVariable name="i[38]" valueReference="46" description="Current demand of amplifier 38" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Current"/>
    </ScalarVariable>
    <ScalarVariable name="i[39]" valueReference="47" description="Current demand of amplifier 39" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Current"/>
    </ScalarVariable>
    <ScalarVariable name="i[40]" valueReference="48" description="Current demand of amplifier 40" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Current"/>
    </ScalarVariable>
    <ScalarVariable name="sel[1]" valueReference="49" description="Quadrant (1..4) whose copy of coil 1 amplifier 1 drives" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <ScalarVariable name="sel[2]" valueReference="50" description="Quadrant (1..4) whose copy of coil 2 amplifier 2 drives" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <ScalarVariable name="sel[3]" valueReference="51" description="Quadrant (1..4) whose copy of coil 3 amplifier 3 drives" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <ScalarVariable name="sel[4]" valueReference="52" description="Quadrant (1..4) whose copy of coil 4 amplifier 4 drives" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <ScalarVariable name="sel[5]" valueReference="53" description="Quadrant (1..4) whose copy of coil 5 amplifier 5 drives" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <ScalarVariable name="sel[6]" valueReference="54" description="Quadrant (1..4) whose copy of coil 6 amplifier 6 drives" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <ScalarVariable name="sel[7]" valueReference="55" description="Quadrant (1..4) whose copy of coil 7 amplifier 7 drives" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <ScalarVariable name="sel[8]" valueReference="56" description="Quadrant (1..4) whose copy of coil 8 amplifier 8 drives" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <ScalarVariable name="sel[9]" valueReference="57" description="Quadrant (1..4) whose copy of coil 9 amplifier 9 drives" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <ScalarVariable name="sel[10]" valueReference="58" description="Quadrant (1..4) whose copy of coil 10 amplifier 10 drives" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <ScalarVariable name="sel[11]" valueReference="59" description="Quadrant (1..4) whose copy of coil 11 amplifier 11 drives" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <ScalarVariable name="sel[12]" valueReference="60" description="Quadrant (1..4) whose copy of coil 12 amplifier 12 drives" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <ScalarVariable name="sel[13]" valueReference="61" description="Quadrant (1..4) whose copy of coil 13 amplifier 13 drives" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <ScalarVariable name="sel[14]" valueReference="62" description="Quadrant (1..4) whose copy of coil 14 amplifier 14 drives" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <ScalarVariable name="sel[15]" valueReference="63" description="Quadrant (1..4) whose copy of coil 15 amplifier 15 drives" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <ScalarVariable name="sel[16]" valueReference="64" description="Quadrant (1..4) whose copy of coil 16 amplifier 16 drives" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <ScalarVariable name="sel[17]" valueReference="65" description="Quadrant (1..4) whose copy of coil 17 amplifier 17 drives" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <ScalarVariable name="sel[18]" valueReference="66" description="Quadrant (1..4) whose copy of coil 18 amplifier 18 drives" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <ScalarVariable name="sel[19]" valueReference="67" description="Quadrant (1..4) whose copy of coil 19 amplifier 19 drives" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <ScalarVariable name="sel[20]" valueReference="68" description="Quadrant (1..4) whose copy of coil 20 amplifier 20 drives" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <ScalarVariable name="sel[21]" valueReference="69" description="Quadrant (1..4) whose copy of coil 21 amplifier 21 drives" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <ScalarVariable name="sel[22]" valueReference="70" description="Quadrant (1..4) whose copy of coil 22 amplifier 22 drives" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <ScalarVariable name="sel[23]" valueReference="71" description="Quadrant (1..4) whose copy of coil 23 amplifier 23 drives" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <ScalarVariable name="sel[24]" valueReference="72" description="Quadrant (1..4) whose copy of coil 24 amplifier 24 drives" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <ScalarVariable name="sel[25]" valueReference="73" description="Quadrant (1..4) whose copy of coil 25 amplifier 25 drives" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <ScalarVariable name="sel[26]" valueReference="74" description="Quadrant (1..4) whose copy of coil 26 amplifier 26 drives" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <ScalarVariable name="sel[27]" valueReference="75" description="Quadrant (1..4) whose copy of coil 27 amplifier 27 drives" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <ScalarVariable name="sel[28]" valueReference="76" description="Quadrant (1..4) whose copy of coil 28 amplifier 28 drives" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <ScalarVariable name="sel[29]" valueReference="77" description="Quadrant (1..4) whose copy of coil 29 amplifier 29 drives" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <ScalarVariable name="sel[30]" valueReference="78" description="Quadrant (1..4) whose copy of coil 30 amplifier 30 drives" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <ScalarVariable name="sel[31]" valueReference="79" description="Quadrant (1..4) whose copy of coil 31 amplifier 31 drives" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <ScalarVariable name="sel[32]" valueReference="80" description="Quadrant (1..4) whose copy of coil 32 amplifier 32 drives" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <ScalarVariable name="sel[33]" valueReference="81" description="Quadrant (1..4) whose copy of coil 33 amplifier 33 drives" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <ScalarVariable name="sel[34]" valueReference="82" description="Quadrant (1..4) whose copy of coil 34 amplifier 34 drives" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <ScalarVariable name="sel[35]" valueReference="83" description="Quadrant (1..4) whose copy of coil 35 amplifier 35 drives" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <ScalarVariable name="sel[36]" valueReference="84" description="Quadrant (1..4) whose copy of coil 36 amplifier 36 drives" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <ScalarVariable name="sel[37]" valueReference="85" description="Quadrant (1..4) whose copy of coil 37 amplifier 37 drives" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <ScalarVariable name="sel[38]" valueReference="86" description="Quadrant (1..4) whose copy of coil 38 amplifier 38 drives" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <ScalarVariable name="sel[39]" valueReference="87" description="Quadrant (1..4) whose copy of coil 39 amplifier 39 drives" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <ScalarVariable name="sel[40]" valueReference="88" description="Quadrant (1..4) whose copy of coil 40 amplifier 40 drives" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <ScalarVariable name="qhat[1]" valueReference="89" description="Estimated pose: x" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Length"/>
    </ScalarVariable>
    <ScalarVariable name="qhat[2]" valueReference="90" description="Estimated pose: y" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Length"/>
    </ScalarVariable>
    <ScalarVariable name="qhat[3]" valueReference="91" description="Estimated pose: z" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Length"/>
    </ScalarVariable>
    <ScalarVariable name="qhat[4]" valueReference="92" description="Estimated pose: rotation chi about x" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Angle"/>
    </ScalarVariable>
    <ScalarVariable name="qhat[5]" valueReference="93" description="Estimated pose: rotation psi about y" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Angle"/>
    </ScalarVariable>
    <ScalarVariable name="qhat[6]" valueReference="94" description="Estimated pose: rotation zeta about z" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Angle"/>
    </ScalarVariable>
    <ScalarVariable name="r[1]" valueReference="95" description="Reference pose: x" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Length"/>
    </ScalarVariable>
    <ScalarVariable name="r[2]" valueReference="96" description="Reference pose: y" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Length"/>
    </ScalarVariable>
    <ScalarVariable name="r[3]" valueReference="97" description="Reference pose: z" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Length"/>
    </ScalarVariable>
    <ScalarVariable name="r[4]" valueReference="98" description="Reference pose: rotation chi about x" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Angle"/>
    </ScalarVariable>
    <ScalarVariable name="r[5]" valueReference="99" description="Reference pose: rotation psi about y" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Angle"/>
    </ScalarVariable>
    <ScalarVariable name="r[6]" valueReference="100" description="Reference pose: rotation zeta about z" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Angle"/>
    </ScalarVariable>
    <ScalarVariable name="What[1]" valueReference="101" description="Wrench demand W-hat: Fx" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Force"/>
    </ScalarVariable>
    <ScalarVariable name="What[2]" valueReference="102" description="Wrench demand W-hat: Fy" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Force"/>
    </ScalarVariable>
    <ScalarVariable name="What[3]" valueReference="103" description="Wrench demand W-hat: Fz" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Force"/>
    </ScalarVariable>
    <ScalarVariable name="What[4]" valueReference="104" description="Wrench demand W-hat: torque about x" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Torque"/>
    </ScalarVariable>
    <ScalarVariable name="What[5]" valueReference="105" description="Wrench demand W-hat: torque about y" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Torque"/>
    </ScalarVariable>
    <ScalarVariable name="What[6]" valueReference="106" description="Wrench demand W-hat: torque about z" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Torque"/>
    </ScalarVariable>
    <ScalarVariable name="Ffhat[1]" valueReference="107" description="Modal force demand F-hat_f of flexible mode 1 (zero: the controlled modes are demanded zero, the others carry no demand)" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="ModalForce"/>
    </ScalarVariable>
    <ScalarVariable name="Ffhat[2]" valueReference="108" description="Modal force demand F-hat_f of flexible mode 2 (zero: the controlled modes are demanded zero, the others carry no demand)" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="ModalForce"/>
    </ScalarVariable>
    <ScalarVariable name="Ffhat[3]" valueReference="109" description="Modal force demand F-hat_f of flexible mode 3 (zero: the controlled modes are demanded zero, the others carry no demand)" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="ModalForce"/>
    </ScalarVariable>
    <ScalarVariable name="Ffhat[4]" valueReference="110" description="Modal force demand F-hat_f of flexible mode 4 (zero: the controlled modes are demanded zero, the others carry no demand)" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="ModalForce"/>
    </ScalarVariable>
    <ScalarVariable name="Ffhat[5]" valueReference="111" description="Modal force demand F-hat_f of flexible mode 5 (zero: the controlled modes are demanded zero, the others carry no demand)" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="ModalForce"/>
    </ScalarVariable>
    <ScalarVariable name="Ffhat[6]" valueReference="112" description="Modal force demand F-hat_f of flexible mode 6 (zero: the controlled modes are demanded zero, the others carry no demand)" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="ModalForce"/>
    </ScalarVariable>
    <ScalarVariable name="Ffhat[7]" valueReference="113" description="Modal force demand F-hat_f of flexible mode 7 (zero: the controlled modes are demanded zero, the others carry no demand)" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="ModalForce"/>
    </ScalarVariable>
    <ScalarVariable name="Ffhat[8]" valueReference="114" description="Modal force demand F-hat_f of flexible mode 8 (zero: the controlled modes are demanded zero, the others carry no demand)" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="ModalForce"/>
    </ScalarVariable>
    <ScalarVariable name="Ffhat[9]" valueReference="115" description="Modal force demand F-hat_f of flexible mode 9 (zero: the controlled modes are demanded zero, the others carry no demand)" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="ModalForce"/>
    </ScalarVariable>
    <ScalarVariable name="commutation" valueReference="116" description="Commutation: 1 rigid-body, eqs. (5)-(6); 2 overactuated, eqs. (10)-(12) (tunable: a change between steps acts from the next sample on)" causality="parameter" variability="tunable" initial="exact">
      <Integer declaredType="Integer [1, 2]" start="2"/>
    </ScalarVariable>
    <ScalarVariable name="nf_ctrl" valueReference="117" description="Number of flexible modes controlled by the overactuated commutation (S_f)" causality="parameter" variability="fixed" initial="exact">
      <Integer declaredType="Integer [0, 9]" start="4"/>
    </ScalarVariable>
    <ScalarVariable name="ff_oa" valueReference="118" description="Overactuation feedforward -Gamma_d(q) i_d of eq. (13) on (tunable)" causality="parameter" variability="tunable" initial="exact">
      <Boolean start="false"/>
    </ScalarVariable>
    <ScalarVariable name="dist_amp" valueReference="119" description="Disturbance current amplitude (tunable: a change between steps acts from the next sample on)" causality="parameter" variability="tunable" initial="exact">
      <Real declaredType="Current [0, 10]" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="dist_freq" valueReference="120" description="Disturbance current frequency (tunable)" causality="parameter" variability="tunable" initial="exact">
      <Real declaredType="Frequency [0, 5000]" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="dist_coil" valueReference="121" description="Amplifier carrying the disturbance, taken out of the commutation (0: none)" causality="parameter" variability="fixed" initial="exact">
      <Integer declaredType="Integer [0, 40]" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="bandwidth" valueReference="122" description="Crossover frequency of the feedback loops" causality="parameter" variability="fixed" initial="exact">
      <Real declaredType="Frequency [0.1, 500]" start="9.5"/>
    </ScalarVariable>
    <ScalarVariable name="x_ref" valueReference="123" description="Set-point x (start of the move)" causality="parameter" variability="fixed" initial="exact">
      <Real declaredType="Length [-0.2, 0.2]" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="y_ref" valueReference="124" description="Set-point y" causality="parameter" variability="fixed" initial="exact">
      <Real declaredType="Length [-0.2, 0.2]" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="z_ref" valueReference="125" description="Set-point z of the centre of mass (default: nominal levitation, 1 mm air gap)" causality="parameter" variability="fixed" initial="exact">
      <Real declaredType="Length [0, 0.05]" start="0.007958543220431205"/>
    </ScalarVariable>
    <ScalarVariable name="traj_dx" valueReference="126" description="Length of the x move of the fourth-order trajectory (0: standstill)" causality="parameter" variability="fixed" initial="exact">
      <Real declaredType="Length [-0.4, 0.4]" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="v_max" valueReference="127" description="Trajectory velocity bound" causality="parameter" variability="fixed" initial="exact">
      <Real declaredType="Velocity [0.000001, 10]" start="0.05"/>
    </ScalarVariable>
    <ScalarVariable name="a_max" valueReference="128" description="Trajectory acceleration bound" causality="parameter" variability="fixed" initial="exact">
      <Real declaredType="Acceleration [0.000001, 100]" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="j_max" valueReference="129" description="Trajectory jerk bound" causality="parameter" variability="fixed" initial="exact">
      <Real declaredType="Jerk [0.000001, 100000]" start="40"/>
    </ScalarVariable>
    <ScalarVariable name="s_max" valueReference="130" description="Trajectory snap bound" causality="parameter" variability="fixed" initial="exact">
      <Real declaredType="Snap [0.000001, 100000000]" start="4000"/>
    </ScalarVariable>
    <ScalarVariable name="t_move" valueReference="131" description="Start time of the move" causality="parameter" variability="fixed" initial="exact">
      <Real declaredType="Time [0, 10000]" start="0.5"/>
    </ScalarVariable>
    <ScalarVariable name="config" valueReference="132" description="JSON/TOML file overriding any default (empty: defaults)" causality="parameter" variability="fixed" initial="exact">
      <String start=""/>
    </ScalarVariable>
    <ScalarVariable name="plant_gain[1]" valueReference="133" description="Mass or inertia used by the design of the x loop" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real declaredType="Mass"/>
    </ScalarVariable>
    <ScalarVariable name="plant_gain[2]" valueReference="134" description="Mass or inertia used by the design of the y loop" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real declaredType="Mass"/>
    </ScalarVariable>
    <ScalarVariable name="plant_gain[3]" valueReference="135" description="Mass or inertia used by the design of the z loop" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real declaredType="Mass"/>
    </ScalarVariable>
    <ScalarVariable name="plant_gain[4]" valueReference="136" description="Mass or inertia used by the design of the rotation chi about x loop" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real declaredType="Inertia"/>
    </ScalarVariable>
    <ScalarVariable name="plant_gain[5]" valueReference="137" description="Mass or inertia used by the design of the rotation psi about y loop" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real declaredType="Inertia"/>
    </ScalarVariable>
    <ScalarVariable name="plant_gain[6]" valueReference="138" description="Mass or inertia used by the design of the rotation zeta about z loop" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real declaredType="Inertia"/>
    </ScalarVariable>
    <ScalarVariable name="kp[1]" valueReference="139" description="Proportional gain of the x loop" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real declaredType="Stiffness"/>
    </ScalarVariable>
    <ScalarVariable name="kp[2]" valueReference="140" description="Proportional gain of the y loop" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real declaredType="Stiffness"/>
    </ScalarVariable>
    <ScalarVariable name="kp[3]" valueReference="141" description="Proportional gain of the z loop" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real declaredType="Stiffness"/>
    </ScalarVariable>
    <ScalarVariable name="kp[4]" valueReference="142" description="Proportional gain of the rotation chi about x loop" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="kp[5]" valueReference="143" description="Proportional gain of the rotation psi about y loop" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="kp[6]" valueReference="144" description="Proportional gain of the rotation zeta about z loop" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="ki[1]" valueReference="145" description="Integral gain of the x loop" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="ki[2]" valueReference="146" description="Integral gain of the y loop" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="ki[3]" valueReference="147" description="Integral gain of the z loop" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="ki[4]" valueReference="148" description="Integral gain of the rotation chi about x loop" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="ki[5]" valueReference="149" description="Integral gain of the rotation psi about y loop" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="ki[6]" valueReference="150" description="Integral gain of the rotation zeta about z loop" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="kd[1]" valueReference="151" description="Derivative gain of the x loop" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real declaredType="Damping"/>
    </ScalarVariable>
    <ScalarVariable name="kd[2]" valueReference="152" description="Derivative gain of the y loop" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real declaredType="Damping"/>
    </ScalarVariable>
    <ScalarVariable name="kd[3]" valueReference="153" description="Derivative gain of the z loop" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real declaredType="Damping"/>
    </ScalarVariable>
    <ScalarVariable name="kd[4]" valueReference="154" description="Derivative gain of the rotation chi about x loop" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="kd[5]" valueReference="155" description="Derivative gain of the rotation psi about y loop" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="kd[6]" valueReference="156" description="Derivative gain of the rotation zeta about z loop" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="f_p[1]" valueReference="157" description="Pole taming the derivative action of the x loop" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real declaredType="Frequency"/>
    </ScalarVariable>
    <ScalarVariable name="f_p[2]" valueReference="158" description="Pole taming the derivative action of the y loop" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real declaredType="Frequency"/>
    </ScalarVariable>
    <ScalarVariable name="f_p[3]" valueReference="159" description="Pole taming the derivative action of the z loop" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real declaredType="Frequency"/>
    </ScalarVariable>
    <ScalarVariable name="f_p[4]" valueReference="160" description="Pole taming the derivative action of the rotation chi about x loop" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real declaredType="Frequency"/>
    </ScalarVariable>
    <ScalarVariable name="f_p[5]" valueReference="161" description="Pole taming the derivative action of the rotation psi about y loop" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real declaredType="Frequency"/>
    </ScalarVariable>
    <ScalarVariable name="f_p[6]" valueReference="162" description="Pole taming the derivative action of the rotation zeta about z loop" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real declaredType="Frequency"/>
    </ScalarVariable>
    <ScalarVariable name="f_lp[1]" valueReference="163" description="Corner of the second-order low-pass of the x loop" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real declaredType="Frequency"/>
    </ScalarVariable>
    <ScalarVariable name="f_lp[2]" valueReference="164" description="Corner of the second-order low-pass of the y loop" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real declaredType="Frequency"/>
    </ScalarVariable>
    <ScalarVariable name="f_lp[3]" valueReference="165" description="Corner of the second-order low-pass of the z loop" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real declaredType="Frequency"/>
    </ScalarVariable>
    <ScalarVariable name="f_lp[4]" valueReference="166" description="Corner of the second-order low-pass of the rotation chi about x loop" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real declaredType="Frequency"/>
    </ScalarVariable>
    <ScalarVariable name="f_lp[5]" valueReference="167" description="Corner of the second-order low-pass of the rotation psi about y loop" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real declaredType="Frequency"/>
    </ScalarVariable>
    <ScalarVariable name="f_lp[6]" valueReference="168" description="Corner of the second-order low-pass of the rotation zeta about z loop" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real declaredType="Frequency"/>
    </ScalarVariable>
    <ScalarVariable name="zeta_lp[1]" valueReference="169" description="Damping ratio of the low-pass of the x loop" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real declaredType="Dimensionless"/>
    </ScalarVariable>
    <ScalarVariable name="zeta_lp[2]" valueReference="170" description="Damping ratio of the low-pass of the y loop" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real declaredType="Dimensionless"/>
    </ScalarVariable>
    <ScalarVariable name="zeta_lp[3]" valueReference="171" description="Damping ratio of the low-pass of the z loop" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real declaredType="Dimensionless"/>
    </ScalarVariable>
    <ScalarVariable name="zeta_lp[4]" valueReference="172" description="Damping ratio of the low-pass of the rotation chi about x loop" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real declaredType="Dimensionless"/>
    </ScalarVariable>
    <ScalarVariable name="zeta_lp[5]" valueReference="173" description="Damping ratio of the low-pass of the rotation psi about y loop" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real declaredType="Dimensionless"/>
    </ScalarVariable>
    <ScalarVariable name="zeta_lp[6]" valueReference="174" description="Damping ratio of the low-pass of the rotation zeta about z loop" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real declaredType="Dimensionless"/>
    </ScalarVariable>
    <ScalarVariable name="phase_margin[1]" valueReference="175" description="Phase margin (continuous design) of the x loop" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="phase_margin[2]" valueReference="176" description="Phase margin (continuous design) of the y loop" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="phase_margin[3]" valueReference="177" description="Phase margin (continuous design) of the z loop" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="phase_margin[4]" valueReference="178" description="Phase margin (continuous design) of the rotation chi about x loop" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="phase_margin[5]" valueReference="179" description="Phase margin (continuous design) of the rotation psi about y loop" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="phase_margin[6]" valueReference="180" description="Phase margin (continuous design) of the rotation zeta about z loop" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="Wpred[1]" valueReference="181" description="Wrench the nominal model predicts for the currents i (disturbance included): Fx" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Force"/>
    </ScalarVariable>
    <ScalarVariable name="Wpred[2]" valueReference="182" description="Wrench the nominal model predicts for the currents i (disturbance included): Fy" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Force"/>
    </ScalarVariable>
    <ScalarVariable name="Wpred[3]" valueReference="183" description="Wrench the nominal model predicts for the currents i (disturbance included): Fz" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Force"/>
    </ScalarVariable>
    <ScalarVariable name="Wpred[4]" valueReference="184" description="Wrench the nominal model predicts for the currents i (disturbance included): torque about x" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Torque"/>
    </ScalarVariable>
    <ScalarVariable name="Wpred[5]" valueReference="185" description="Wrench the nominal model predicts for the currents i (disturbance included): torque about y" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Torque"/>
    </ScalarVariable>
    <ScalarVariable name="Wpred[6]" valueReference="186" description="Wrench the nominal model predicts for the currents i (disturbance included): torque about z" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="Torque"/>
    </ScalarVariable>
    <ScalarVariable name="Ffpred[1]" valueReference="187" description="Modal force of flexible mode 1 the nominal model predicts for the currents i (disturbance included)" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="ModalForce"/>
    </ScalarVariable>
    <ScalarVariable name="Ffpred[2]" valueReference="188" description="Modal force of flexible mode 2 the nominal model predicts for the currents i (disturbance included)" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="ModalForce"/>
    </ScalarVariable>
    <ScalarVariable name="Ffpred[3]" valueReference="189" description="Modal force of flexible mode 3 the nominal model predicts for the currents i (disturbance included)" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="ModalForce"/>
    </ScalarVariable>
    <ScalarVariable name="Ffpred[4]" valueReference="190" description="Modal force of flexible mode 4 the nominal model predicts for the currents i (disturbance included)" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="ModalForce"/>
    </ScalarVariable>
    <ScalarVariable name="Ffpred[5]" valueReference="191" description="Modal force of flexible mode 5 the nominal model predicts for the currents i (disturbance included)" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="ModalForce"/>
    </ScalarVariable>
    <ScalarVariable name="Ffpred[6]" valueReference="192" description="Modal force of flexible mode 6 the nominal model predicts for the currents i (disturbance included)" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="ModalForce"/>
    </ScalarVariable>
    <ScalarVariable name="Ffpred[7]" valueReference="193" description="Modal force of flexible mode 7 the nominal model predicts for the currents i (disturbance included)" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="ModalForce"/>
    </ScalarVariable>
    <ScalarVariable name="Ffpred[8]" valueReference="194" description="Modal force of flexible mode 8 the nominal model predicts for the currents i (disturbance included)" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="ModalForce"/>
    </ScalarVariable>
    <ScalarVariable name="Ffpred[9]" valueReference="195" description="Modal force of flexible mode 9 the nominal model predicts for the currents i (disturbance included)" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="ModalForce"/>
    </ScalarVariable>
    <ScalarVariable name="switch_hysteresis" valueReference="196" description="Switching hysteresis: an amplifier changes coil copy only once the plate is this far past the line where the two copies are equally near (0: plain nearest copy)" causality="parameter" variability="fixed" initial="exact">
      <Real declaredType="Length [0, 0.0008]" start="0.0005"/>
    </ScalarVariable>
    <ScalarVariable name="nf_est" valueReference="197" description="Number of flexible modes estimated next to the pose from the nine interferometers (0: rigid-body fit; at most 3, the redundant readings)" causality="parameter" variability="fixed" initial="exact">
      <Integer declaredType="Integer [0, 3]" start="2"/>
    </ScalarVariable>
    <ScalarVariable name="qfhat[1]" valueReference="198" description="Estimated modal coordinate of flexible mode 1 (mass-normalised; zero beyond nf_est)" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="ModalCoordinate"/>
    </ScalarVariable>
    <ScalarVariable name="qfhat[2]" valueReference="199" description="Estimated modal coordinate of flexible mode 2 (mass-normalised; zero beyond nf_est)" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="ModalCoordinate"/>
    </ScalarVariable>
    <ScalarVariable name="qfhat[3]" valueReference="200" description="Estimated modal coordinate of flexible mode 3 (mass-normalised; zero beyond nf_est)" causality="output" variability="discrete" initial="calculated">
      <Real declaredType="ModalCoordinate"/>
    </ScalarVariable>
    <ScalarVariable name="modal_damping" valueReference="201" description="Damping ratio added to the estimated flexible modes 1..min(nf_est, nf_ctrl) by modal feedback through the overactuated commutation (0: off, the paper&apos;s controller; tunable)" causality="parameter" variability="tunable" initial="exact">
      <Real declaredType="Dimensionless [0, 1]" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="offset_meas[1]" valueReference="202" description="Measured metrology offset (the plant&apos;s eddy-current reading offset_meas: the metrology frame&apos;s pose in the stator frame), which moves the commutation pose; 0 = not connected: x" causality="input" variability="continuous">
      <Real declaredType="Length" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="offset_meas[2]" valueReference="203" description="Measured metrology offset (the plant&apos;s eddy-current reading offset_meas: the metrology frame&apos;s pose in the stator frame), which moves the commutation pose; 0 = not connected: y" causality="input" variability="continuous">
      <Real declaredType="Length" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="offset_meas[3]" valueReference="204" description="Measured metrology offset (the plant&apos;s eddy-current reading offset_meas: the metrology frame&apos;s pose in the stator frame), which moves the commutation pose; 0 = not connected: z" causality="input" variability="continuous">
      <Real declaredType="Length" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="offset_meas[4]" valueReference="205" description="Measured metrology offset (the plant&apos;s eddy-current reading offset_meas: the metrology frame&apos;s pose in the stator frame), which moves the commutation pose; 0 = not connected: rotation chi about x" causality="input" variability="continuous">
      <Real declaredType="Angle" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="offset_meas[5]" valueReference="206" description="Measured metrology offset (the plant&apos;s eddy-current reading offset_meas: the metrology frame&apos;s pose in the stator frame), which moves the commutation pose; 0 = not connected: rotation psi about y" causality="input" variability="continuous">
      <Real declaredType="Angle" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="offset_meas[6]" valueReference="207" description="Measured metrology offset (the plant&apos;s eddy-current reading offset_meas: the metrology frame&apos;s pose in the stator frame), which moves the commutation pose; 0 = not connected: rotation zeta about z" causality="input" variability="continuous">
      <Real declaredType="Angle" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="offset_filter" valueReference="208" description="Time constant of the first-order low-pass on offset_meas (0: the raw reading)" causality="parameter" variability="fixed" initial="exact">
      <Real declaredType="Time [0, 100]" start="10"/>
    </ScalarVariable>
    <ScalarVariable name="comm_delay" valueReference="209" description="Samples of delay the master&apos;s communication order adds between these outputs and the plant, which the delay compensation (feedforward lead, pose prediction, modal-damping phase) includes: 1 for a Jacobi master (outputs at t_k reach the plant at t_k+1: the project&apos;s master, fmpy&apos;s SSP runner), 0 when the controller steps first and the plant gets its currents in the same step (the container DLPMSystem.fmu sets 0)" causality="parameter" variability="fixed" initial="exact">
      <Integer declaredType="Integer [0, 10]" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="amplifier_bandwidth" valueReference="210" description="Bandwidth of the amplifiers&apos; current loop (first order) that the delay compensation includes (its time constant adds to the lead); 0 = ideal amplifiers, the nominal model&apos;s" causality="parameter" variability="fixed" initial="exact">
      <Real declaredType="Frequency [0, 1000000]" start="0"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="10"/>
      <Unknown index="11"/>
      <Unknown index="12"/>
      <Unknown index="13"/>
      <Unknown index="14"/>
      <Unknown index="15"/>
      <Unknown index="16"/>
      <Unknown index="17"/>
      <Unknown index="18"/>
      <Unknown index="19"/>
      <Unknown index="20"/>
      <Unknown index="21"/>
      <Unknown index="22"/>
      <Unknown index="23"/>
      <Unknown index="24"/>
      <Unknown index="25"/>
      <Unknown index="26"/>
      <Unknown index="27"/>
      <Unknown index="28"/>
      <Unknown index="29"/>
      <Unknown index="30"/>
      <Unknown index="31"/>
      <Unknown index="32"/>
      <Unknown index="33"/>
      <Unknown index="34"/>
      <Unknown index="35"/>
      <Unknown index="36"/>
      <Unknown index="37"/>
      <Unknown index="38"/>
      <Unknown index="39"/>
      <Unknown index="40"/>
      <Unknown index="41"/>
      <Unknown index="42"/>
      <Unknown index="43"/>
      <Unknown index="44"/>
      <Unknown index="45"/>
      <Unknown index="46"/>
      <Unknown index="47"/>
      <Unknown index="48"/>
      <Unknown index="49"/>
      <Unknown index="50"/>
      <Unknown index="51"/>
      <Unknown index="52"/>
      <Unknown index="53"/>
      <Unknown index="54"/>
      <Unknown index="55"/>
      <Unknown index="56"/>
      <Unknown index="57"/>
      <Unknown index="58"/>
      <Unknown index="59"/>
      <Unknown index="60"/>
      <Unknown index="61"/>
      <Unknown index="62"/>
      <Unknown index="63"/>
      <Unknown index="64"/>
      <Unknown index="65"/>
      <Unknown index="66"/>
      <Unknown index="67"/>
      <Unknown index="68"/>
      <Unknown index="69"/>
      <Unknown index="70"/>
      <Unknown index="71"/>
      <Unknown index="72"/>
      <Unknown index="73"/>
      <Unknown index="74"/>
      <Unknown index="75"/>
      <Unknown index="76"/>
      <Unknown index="77"/>
      <Unknown index="78"/>
      <Unknown index="79"/>
      <Unknown index="80"/>
      <Unknown index="81"/>
      <Unknown index="82"/>
      <Unknown index="83"/>
      <Unknown index="84"/>
      <Unknown index="85"/>
      <Unknown index="86"/>
      <Unknown index="87"/>
      <Unknown index="88"/>
      <Unknown index="89"/>
      <Unknown index="90"/>
      <Unknown index="91"/>
      <Unknown index="92"/>
      <Unknown index="93"/>
      <Unknown index="94"/>
      <Unknown index="95"/>
      <Unknown index="96"/>
      <Unknown index="97"/>
      <Unknown index="98"/>
      <Unknown index="99"/>
      <Unknown index="100"/>
      <Unknown index="101"/>
      <Unknown index="102"/>
      <Unknown index="103"/>
      <Unknown index="104"/>
      <Unknown index="105"/>
      <Unknown index="106"/>
      <Unknown index="107"/>
      <Unknown index="108"/>
      <Unknown index="109"/>
      <Unknown index="110"/>
      <Unknown index="111"/>
      <Unknown index="112"/>
      <Unknown index="113"/>
      <Unknown index="114"/>
      <Unknown index="115"/>
      <Unknown index="116"/>
      <Unknown index="182"/>
      <Unknown index="183"/>
      <Unknown index="184"/>
      <Unknown index="185"/>
      <Unknown index="186"/>
      <Unknown index="187"/>
      <Unknown index="188"/>
      <Unknown index="189"/>
      <Unknown index="190"/>
      <Unknown index="191"/>
      <Unknown index="192"/>
      <Unknown index="193"/>
      <Unknown index="194"/>
      <Unknown index="195"/>
      <Unknown index="196"/>
      <Unknown index="199"/>
      <Unknown index="200"/>
      <Unknown index="201"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="10"/>
      <Unknown index="11"/>
      <Unknown index="12"/>
      <Unknown index="13"/>
      <Unknown index="14"/>
      <Unknown index="15"/>
      <Unknown index="16"/>
      <Unknown index="17"/>
      <Unknown index="18"/>
      <Unknown index="19"/>
      <Unknown index="20"/>
      <Unknown index="21"/>
      <Unknown index="22"/>
      <Unknown index="23"/>
      <Unknown index="24"/>
      <Unknown index="25"/>
      <Unknown index="26"/>
      <Unknown index="27"/>
      <Unknown index="28"/>
      <Unknown index="29"/>
      <Unknown index="30"/>
      <Unknown index="31"/>
      <Unknown index="32"/>
      <Unknown index="33"/>
      <Unknown index="34"/>
      <Unknown index="35"/>
      <Unknown index="36"/>
      <Unknown index="37"/>
      <Unknown index="38"/>
      <Unknown index="39"/>
      <Unknown index="40"/>
      <Unknown index="41"/>
      <Unknown index="42"/>
      <Unknown index="43"/>
      <Unknown index="44"/>
      <Unknown index="45"/>
      <Unknown index="46"/>
      <Unknown index="47"/>
      <Unknown index="48"/>
      <Unknown index="49"/>
      <Unknown index="50"/>
      <Unknown index="51"/>
      <Unknown index="52"/>
      <Unknown index="53"/>
      <Unknown index="54"/>
      <Unknown index="55"/>
      <Unknown index="56"/>
      <Unknown index="57"/>
      <Unknown index="58"/>
      <Unknown index="59"/>
      <Unknown index="60"/>
      <Unknown index="61"/>
      <Unknown index="62"/>
      <Unknown index="63"/>
      <Unknown index="64"/>
      <Unknown index="65"/>
      <Unknown index="66"/>
      <Unknown index="67"/>
      <Unknown index="68"/>
      <Unknown index="69"/>
      <Unknown index="70"/>
      <Unknown index="71"/>
      <Unknown index="72"/>
      <Unknown index="73"/>
      <Unknown index="74"/>
      <Unknown index="75"/>
      <Unknown index="76"/>
      <Unknown index="77"/>
      <Unknown index="78"/>
      <Unknown index="79"/>
      <Unknown index="80"/>
      <Unknown index="81"/>
      <Unknown index="82"/>
      <Unknown index="83"/>
      <Unknown index="84"/>
      <Unknown index="85"/>
      <Unknown index="86"/>
      <Unknown index="87"/>
      <Unknown index="88"/>
      <Unknown index="89"/>
      <Unknown index="90"/>
      <Unknown index="91"/>
      <Unknown index="92"/>
      <Unknown index="93"/>
      <Unknown index="94"/>
      <Unknown index="95"/>
      <Unknown index="96"/>
      <Unknown index="97"/>
      <Unknown index="98"/>
      <Unknown index="99"/>
      <Unknown index="100"/>
      <Unknown index="101"/>
      <Unknown index="102"/>
      <Unknown index="103"/>
      <Unknown index="104"/>
      <Unknown index="105"/>
      <Unknown index="106"/>
      <Unknown index="107"/>
      <Unknown index="108"/>
      <Unknown index="109"/>
      <Unknown index="110"/>
      <Unknown index="111"/>
      <Unknown index="112"/>
      <Unknown index="113"/>
      <Unknown index="114"/>
      <Unknown index="115"/>
      <Unknown index="116"/>
      <Unknown index="134"/>
      <Unknown index="135"/>
      <Unknown index="136"/>
      <Unknown index="137"/>
      <Unknown index="138"/>
      <Unknown index="139"/>
      <Unknown index="140"/>
      <Unknown index="141"/>
      <Unknown index="142"/>
      <Unknown index="143"/>
      <Unknown index="144"/>
      <Unknown index="145"/>
      <Unknown index="146"/>
      <Unknown index="147"/>
      <Unknown index="148"/>
      <Unknown index="149"/>
      <Unknown index="150"/>
      <Unknown index="151"/>
      <Unknown index="152"/>
      <Unknown index="153"/>
      <Unknown index="154"/>
      <Unknown index="155"/>
      <Unknown index="156"/>
      <Unknown index="157"/>
      <Unknown index="158"/>
      <Unknown index="159"/>
      <Unknown index="160"/>
      <Unknown index="161"/>
      <Unknown index="162"/>
      <Unknown index="163"/>
      <Unknown index="164"/>
      <Unknown index="165"/>
      <Unknown index="166"/>
      <Unknown index="167"/>
      <Unknown index="168"/>
      <Unknown index="169"/>
      <Unknown index="170"/>
      <Unknown index="171"/>
      <Unknown index="172"/>
      <Unknown index="173"/>
      <Unknown index="174"/>
      <Unknown index="175"/>
      <Unknown index="176"/>
      <Unknown index="177"/>
      <Unknown index="178"/>
      <Unknown index="179"/>
      <Unknown index="180"/>
      <Unknown index="181"/>
      <Unknown index="182"/>
      <Unknown index="183"/>
      <Unknown index="184"/>
      <Unknown index="185"/>
      <Unknown index="186"/>
      <Unknown index="187"/>
      <Unknown index="188"/>
      <Unknown index="189"/>
      <Unknown index="190"/>
      <Unknown index="191"/>
      <Unknown index="192"/>
      <Unknown index="193"/>
      <Unknown index="194"/>
      <Unknown index="195"/>
      <Unknown index="196"/>
      <Unknown index="199"/>
      <Unknown index="200"/>
      <Unknown index="201"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
