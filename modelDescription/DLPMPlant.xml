<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="DLPMPlant" guid="{4b42325b-e662-c0d1-1f7a-6420548bc79e}" description="Double layer planar motor plant: 160 coils (40 amplifiers), 281-magnet flexible plate, 9+25 interferometers. Outputs at the end of each step; inputs held over it (zero-order hold)." author="DLPM co-simulation project" version="0.1.0" generationTool="fmi2 layer 0.1.0 (Rust)" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="DLPMPlant" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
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
  </UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="Current">
      <Real quantity="Current" unit="A"/>
    </SimpleType>
    <SimpleType name="Length">
      <Real quantity="Length" unit="m"/>
    </SimpleType>
    <SimpleType name="Angle">
      <Real quantity="Angle" unit="rad"/>
    </SimpleType>
    <SimpleType name="ModalCoordinate">
      <Real quantity="ModalCoordinate" unit="m.kg0.5"/>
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
    <SimpleType name="Dimensionless">
      <Real quantity="Dimensionless" unit="1"/>
    </SimpleType>
    <SimpleType name="Current [-10, 10]">
      <Real quantity="Current" unit="A" min="-10" max="10"/>
    </SimpleType>
    <SimpleType name="Integer [0, 4]">
      <Integer min="0" max="4"/>
    </SimpleType>
    <SimpleType name="Length [-0.2, 0.2]">
      <Real quantity="Length" unit="m" min="-0.2" max="0.2"/>
    </SimpleType>
    <SimpleType name="Length [0, 0.05]">
      <Real quantity="Length" unit="m" min="0" max="0.05"/>
    </SimpleType>
    <SimpleType name="Length [0, 0.000001]">
      <Real quantity="Length" unit="m" min="0" max="0.000001"/>
    </SimpleType>
    <SimpleType name="Dimensionless [0, 1]">
      <Real quantity="Dimensionless" unit="1" min="0" max="1"/>
    </SimpleType>
    <SimpleType name="Dimensionless [0, 100]">
      <Real quantity="Dimensionless" unit="1" min="0" max="100"/>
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
    <ScalarVariable name="i[1]" valueReference="0" description="Current of amplifier 1, held over the step" causality="input" variability="continuous">
      <Real declaredType="Current [-10, 10]" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="i[2]" valueReference="1" description="Current of amplifier 2, held over the step" causality="input" variability="continuous">
      <Real declaredType="Current [-10, 10]" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="i[3]" valueReference="2" description="Current of amplifier 3, held over the step" causality="input" variability="continuous">
      <Real declaredType="Current [-10, 10]" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="i[4]" valueReference="3" description="Current of amplifier 4, held over the step" causality="input" variability="continuous">
      <Real declaredType="Current [-10, 10]" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="i[5]" valueReference="4" description="Current of amplifier 5, held over the step" causality="input" variability="continuous">
      <Real declaredType="Current [-10, 10]" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="i[6]" valueReference="5" description="Current of amplifier 6, held over the step" causality="input" variability="continuous">
      <Real declaredType="Current [-10, 10]" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="i[7]" valueReference="6" description="Current of amplifier 7, held over the step" causality="input" variability="continuous">
      <Real declaredType="Current [-10, 10]" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="i[8]" valueReference="7" description="Current of amplifier 8, held over the step" causality="input" variability="continuous">
      <Real declaredType="Current [-10, 10]" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="i[9]" valueReference="8" description="Current of amplifier 9, held over the step" causality="input" variability="continuous">
      <Real declaredType="Current [-10, 10]" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="i[10]" valueReference="9" description="Current of amplifier 10, held over the step" causality="input" variability="continuous">
      <Real declaredType="Current [-10, 10]" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="i[11]" valueReference="10" description="Current of amplifier 11, held over the step" causality="input" variability="continuous">
      <Real declaredType="Current [-10, 10]" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="i[12]" valueReference="11" description="Current of amplifier 12, held over the step" causality="input" variability="continuous">
      <Real declaredType="Current [-10, 10]" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="i[13]" valueReference="12" description="Current of amplifier 13, held over the step" causality="input" variability="continuous">
      <Real declaredType="Current [-10, 10]" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="i[14]" valueReference="13" description="Current of amplifier 14, held over the step" causality="input" variability="continuous">
      <Real declaredType="Current [-10, 10]" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="i[15]" valueReference="14" description="Current of amplifier 15, held over the step" causality="input" variability="continuous">
      <Real declaredType="Current [-10, 10]" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="i[16]" valueReference="15" description="Current of amplifier 16, held over the step" causality="input" variability="continuous">
      <Real declaredType="Current [-10, 10]" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="i[17]" valueReference="16" description="Current of amplifier 17, held over the step" causality="input" variability="continuous">
      <Real declaredType="Current [-10, 10]" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="i[18]" valueReference="17" description="Current of amplifier 18, held over the step" causality="input" variability="continuous">
      <Real declaredType="Current [-10, 10]" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="i[19]" valueReference="18" description="Current of amplifier 19, held over the step" causality="input" variability="continuous">
      <Real declaredType="Current [-10, 10]" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="i[20]" valueReference="19" description="Current of amplifier 20, held over the step" causality="input" variability="continuous">
      <Real declaredType="Current [-10, 10]" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="i[21]" valueReference="20" description="Current of amplifier 21, held over the step" causality="input" variability="continuous">
      <Real declaredType="Current [-10, 10]" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="i[22]" valueReference="21" description="Current of amplifier 22, held over the step" causality="input" variability="continuous">
      <Real declaredType="Current [-10, 10]" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="i[23]" valueReference="22" description="Current of amplifier 23, held over the step" causality="input" variability="continuous">
      <Real declaredType="Current [-10, 10]" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="i[24]" valueReference="23" description="Current of amplifier 24, held over the step" causality="input" variability="continuous">
      <Real declaredType="Current [-10, 10]" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="i[25]" valueReference="24" description="Current of amplifier 25, held over the step" causality="input" variability="continuous">
      <Real declaredType="Current [-10, 10]" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="i[26]" valueReference="25" description="Current of amplifier 26, held over the step" causality="input" variability="continuous">
      <Real declaredType="Current [-10, 10]" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="i[27]" valueReference="26" description="Current of amplifier 27, held over the step" causality="input" variability="continuous">
      <Real declaredType="Current [-10, 10]" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="i[28]" valueReference="27" description="Current of amplifier 28, held over the step" causality="input" variability="continuous">
      <Real declaredType="Current [-10, 10]" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="i[29]" valueReference="28" description="Current of amplifier 29, held over the step" causality="input" variability="continuous">
      <Real declaredType="Current [-10, 10]" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="i[30]" valueReference="29" description="Current of amplifier 30, held over the step" causality="input" variability="continuous">
      <Real declaredType="Current [-10, 10]" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="i[31]" valueReference="30" description="Current of amplifier 31, held over the step" causality="input" variability="continuous">
      <Real declaredType="Current [-10, 10]" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="i[32]" valueReference="31" description="Current of amplifier 32, held over the step" causality="input" variability="continuous">
      <Real declaredType="Current [-10, 10]" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="i[33]" valueReference="32" description="Current of amplifier 33, held over the step" causality="input" variability="continuous">
      <Real declaredType="Current [-10, 10]" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="i[34]" valueReference="33" description="Current of amplifier 34, held over the step" causality="input" variability="continuous">
      <Real declaredType="Current [-10, 10]" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="i[35]" valueReference="34" description="Current of amplifier 35, held over the step" causality="input" variability="continuous">
      <Real declaredType="Current [-10, 10]" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="i[36]" valueReference="35" description="Current of amplifier 36, held over the step" causality="input" variability="continuous">
      <Real declaredType="Current [-10, 10]" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="i[37]" valueReference="36" description="Current of amplifier 37, held over the step" causality="input" variability="continuous">
      <Real declaredType="Current [-10, 10]" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="i[38]" valueReference="37" description="Current of amplifier 38, held over the step" causality="input" variability="continuous">
      <Real declaredType="Current [-10, 10]" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="i[39]" valueReference="38" description="Current of amplifier 39, held over the step" causality="input" variability="continuous">
      <Real declaredType="Current [-10, 10]" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="i[40]" valueReference="39" description="Current of amplifier 40, held over the step" causality="input" variability="continuous">
      <Real declaredType="Current [-10, 10]" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="sel[1]" valueReference="40" description="Quadrant (1..4) whose copy of coil 1 amplifier 1 drives (the controller&apos;s switching output); 0 = amplifier disconnected" causality="input" variability="discrete">
      <Integer declaredType="Integer [0, 4]" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="sel[2]" valueReference="41" description="Quadrant (1..4) whose copy of coil 2 amplifier 2 drives (the controller&apos;s switching output); 0 = amplifier disconnected" causality="input" variability="discrete">
      <Integer declaredType="Integer [0, 4]" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="sel[3]" valueReference="42" description="Quadrant (1..4) whose copy of coil 3 amplifier 3 drives (the controller&apos;s switching output); 0 = amplifier disconnected" causality="input" variability="discrete">
      <Integer declaredType="Integer [0, 4]" start="2"/>
    </ScalarVariable>
    <ScalarVariable name="sel[4]" valueReference="43" description="Quadrant (1..4) whose copy of coil 4 amplifier 4 drives (the controller&apos;s switching output); 0 = amplifier disconnected" causality="input" variability="discrete">
      <Integer declaredType="Integer [0, 4]" start="2"/>
    </ScalarVariable>
    <ScalarVariable name="sel[5]" valueReference="44" description="Quadrant (1..4) whose copy of coil 5 amplifier 5 drives (the controller&apos;s switching output); 0 = amplifier disconnected" causality="input" variability="discrete">
      <Integer declaredType="Integer [0, 4]" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="sel[6]" valueReference="45" description="Quadrant (1..4) whose copy of coil 6 amplifier 6 drives (the controller&apos;s switching output); 0 = amplifier disconnected" causality="input" variability="discrete">
      <Integer declaredType="Integer [0, 4]" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="sel[7]" valueReference="46" description="Quadrant (1..4) whose copy of coil 7 amplifier 7 drives (the controller&apos;s switching output); 0 = amplifier disconnected" causality="input" variability="discrete">
      <Integer declaredType="Integer [0, 4]" start="2"/>
    </ScalarVariable>
    <ScalarVariable name="sel[8]" valueReference="47" description="Quadrant (1..4) whose copy of coil 8 amplifier 8 drives (the controller&apos;s switching output); 0 = amplifier disconnected" causality="input" variability="discrete">
      <Integer declaredType="Integer [0, 4]" start="2"/>
    </ScalarVariable>
    <ScalarVariable name="sel[9]" valueReference="48" description="Quadrant (1..4) whose copy of coil 9 amplifier 9 drives (the controller&apos;s switching output); 0 = amplifier disconnected" causality="input" variability="discrete">
      <Integer declaredType="Integer [0, 4]" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="sel[10]" valueReference="49" description="Quadrant (1..4) whose copy of coil 10 amplifier 10 drives (the controller&apos;s switching output); 0 = amplifier disconnected" causality="input" variability="discrete">
      <Integer declaredType="Integer [0, 4]" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="sel[11]" valueReference="50" description="Quadrant (1..4) whose copy of coil 11 amplifier 11 drives (the controller&apos;s switching output); 0 = amplifier disconnected" causality="input" variability="discrete">
      <Integer declaredType="Integer [0, 4]" start="2"/>
    </ScalarVariable>
    <ScalarVariable name="sel[12]" valueReference="51" description="Quadrant (1..4) whose copy of coil 12 amplifier 12 drives (the controller&apos;s switching output); 0 = amplifier disconnected" causality="input" variability="discrete">
      <Integer declaredType="Integer [0, 4]" start="2"/>
    </ScalarVariable>
    <ScalarVariable name="sel[13]" valueReference="52" description="Quadrant (1..4) whose copy of coil 13 amplifier 13 drives (the controller&apos;s switching output); 0 = amplifier disconnected" causality="input" variability="discrete">
      <Integer declaredType="Integer [0, 4]" start="4"/>
    </ScalarVariable>
    <ScalarVariable name="sel[14]" valueReference="53" description="Quadrant (1..4) whose copy of coil 14 amplifier 14 drives (the controller&apos;s switching output); 0 = amplifier disconnected" causality="input" variability="discrete">
      <Integer declaredType="Integer [0, 4]" start="4"/>
    </ScalarVariable>
    <ScalarVariable name="sel[15]" valueReference="54" description="Quadrant (1..4) whose copy of coil 15 amplifier 15 drives (the controller&apos;s switching output); 0 = amplifier disconnected" causality="input" variability="discrete">
      <Integer declaredType="Integer [0, 4]" start="3"/>
    </ScalarVariable>
    <ScalarVariable name="sel[16]" valueReference="55" description="Quadrant (1..4) whose copy of coil 16 amplifier 16 drives (the controller&apos;s switching output); 0 = amplifier disconnected" causality="input" variability="discrete">
      <Integer declaredType="Integer [0, 4]" start="3"/>
    </ScalarVariable>
    <ScalarVariable name="sel[17]" valueReference="56" description="Quadrant (1..4) whose copy of coil 17 amplifier 17 drives (the controller&apos;s switching output); 0 = amplifier disconnected" causality="input" variability="discrete">
      <Integer declaredType="Integer [0, 4]" start="4"/>
    </ScalarVariable>
    <ScalarVariable name="sel[18]" valueReference="57" description="Quadrant (1..4) whose copy of coil 18 amplifier 18 drives (the controller&apos;s switching output); 0 = amplifier disconnected" causality="input" variability="discrete">
      <Integer declaredType="Integer [0, 4]" start="4"/>
    </ScalarVariable>
    <ScalarVariable name="sel[19]" valueReference="58" description="Quadrant (1..4) whose copy of coil 19 amplifier 19 drives (the controller&apos;s switching output); 0 = amplifier disconnected" causality="input" variability="discrete">
      <Integer declaredType="Integer [0, 4]" start="3"/>
    </ScalarVariable>
    <ScalarVariable name="sel[20]" valueReference="59" description="Quadrant (1..4) whose copy of coil 20 amplifier 20 drives (the controller&apos;s switching output); 0 = amplifier disconnected" causality="input" variability="discrete">
      <Integer declaredType="Integer [0, 4]" start="3"/>
    </ScalarVariable>
    <ScalarVariable name="sel[21]" valueReference="60" description="Quadrant (1..4) whose copy of coil 21 amplifier 21 drives (the controller&apos;s switching output); 0 = amplifier disconnected" causality="input" variability="discrete">
      <Integer declaredType="Integer [0, 4]" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="sel[22]" valueReference="61" description="Quadrant (1..4) whose copy of coil 22 amplifier 22 drives (the controller&apos;s switching output); 0 = amplifier disconnected" causality="input" variability="discrete">
      <Integer declaredType="Integer [0, 4]" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="sel[23]" valueReference="62" description="Quadrant (1..4) whose copy of coil 23 amplifier 23 drives (the controller&apos;s switching output); 0 = amplifier disconnected" causality="input" variability="discrete">
      <Integer declaredType="Integer [0, 4]" start="4"/>
    </ScalarVariable>
    <ScalarVariable name="sel[24]" valueReference="63" description="Quadrant (1..4) whose copy of coil 24 amplifier 24 drives (the controller&apos;s switching output); 0 = amplifier disconnected" causality="input" variability="discrete">
      <Integer declaredType="Integer [0, 4]" start="4"/>
    </ScalarVariable>
    <ScalarVariable name="sel[25]" valueReference="64" description="Quadrant (1..4) whose copy of coil 25 amplifier 25 drives (the controller&apos;s switching output); 0 = amplifier disconnected" causality="input" variability="discrete">
      <Integer declaredType="Integer [0, 4]" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="sel[26]" valueReference="65" description="Quadrant (1..4) whose copy of coil 26 amplifier 26 drives (the controller&apos;s switching output); 0 = amplifier disconnected" causality="input" variability="discrete">
      <Integer declaredType="Integer [0, 4]" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="sel[27]" valueReference="66" description="Quadrant (1..4) whose copy of coil 27 amplifier 27 drives (the controller&apos;s switching output); 0 = amplifier disconnected" causality="input" variability="discrete">
      <Integer declaredType="Integer [0, 4]" start="4"/>
    </ScalarVariable>
    <ScalarVariable name="sel[28]" valueReference="67" description="Quadrant (1..4) whose copy of coil 28 amplifier 28 drives (the controller&apos;s switching output); 0 = amplifier disconnected" causality="input" variability="discrete">
      <Integer declaredType="Integer [0, 4]" start="4"/>
    </ScalarVariable>
    <ScalarVariable name="sel[29]" valueReference="68" description="Quadrant (1..4) whose copy of coil 29 amplifier 29 drives (the controller&apos;s switching output); 0 = amplifier disconnected" causality="input" variability="discrete">
      <Integer declaredType="Integer [0, 4]" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="sel[30]" valueReference="69" description="Quadrant (1..4) whose copy of coil 30 amplifier 30 drives (the controller&apos;s switching output); 0 = amplifier disconnected" causality="input" variability="discrete">
      <Integer declaredType="Integer [0, 4]" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="sel[31]" valueReference="70" description="Quadrant (1..4) whose copy of coil 31 amplifier 31 drives (the controller&apos;s switching output); 0 = amplifier disconnected" causality="input" variability="discrete">
      <Integer declaredType="Integer [0, 4]" start="3"/>
    </ScalarVariable>
    <ScalarVariable name="sel[32]" valueReference="71" description="Quadrant (1..4) whose copy of coil 32 amplifier 32 drives (the controller&apos;s switching output); 0 = amplifier disconnected" causality="input" variability="discrete">
      <Integer declaredType="Integer [0, 4]" start="3"/>
    </ScalarVariable>
    <ScalarVariable name="sel[33]" valueReference="72" description="Quadrant (1..4) whose copy of coil 33 amplifier 33 drives (the controller&apos;s switching output); 0 = amplifier disconnected" causality="input" variability="discrete">
      <Integer declaredType="Integer [0, 4]" start="2"/>
    </ScalarVariable>
    <ScalarVariable name="sel[34]" valueReference="73" description="Quadrant (1..4) whose copy of coil 34 amplifier 34 drives (the controller&apos;s switching output); 0 = amplifier disconnected" causality="input" variability="discrete">
      <Integer declaredType="Integer [0, 4]" start="2"/>
    </ScalarVariable>
    <ScalarVariable name="sel[35]" valueReference="74" description="Quadrant (1..4) whose copy of coil 35 amplifier 35 drives (the controller&apos;s switching output); 0 = amplifier disconnected" causality="input" variability="discrete">
      <Integer declaredType="Integer [0, 4]" start="3"/>
    </ScalarVariable>
    <ScalarVariable name="sel[36]" valueReference="75" description="Quadrant (1..4) whose copy of coil 36 amplifier 36 drives (the controller&apos;s switching output); 0 = amplifier disconnected" causality="input" variability="discrete">
      <Integer declaredType="Integer [0, 4]" start="3"/>
    </ScalarVariable>
    <ScalarVariable name="sel[37]" valueReference="76" description="Quadrant (1..4) whose copy of coil 37 amplifier 37 drives (the controller&apos;s switching output); 0 = amplifier disconnected" causality="input" variability="discrete">
      <Integer declaredType="Integer [0, 4]" start="2"/>
    </ScalarVariable>
    <ScalarVariable name="sel[38]" valueReference="77" description="Quadrant (1..4) whose copy of coil 38 amplifier 38 drives (the controller&apos;s switching output); 0 = amplifier disconnected" causality="input" variability="discrete">
      <Integer declaredType="Integer [0, 4]" start="2"/>
    </ScalarVariable>
    <ScalarVariable name="sel[39]" valueReference="78" description="Quadrant (1..4) whose copy of coil 39 amplifier 39 drives (the controller&apos;s switching output); 0 = amplifier disconnected" causality="input" variability="discrete">
      <Integer declaredType="Integer [0, 4]" start="3"/>
    </ScalarVariable>
    <ScalarVariable name="sel[40]" valueReference="79" description="Quadrant (1..4) whose copy of coil 40 amplifier 40 drives (the controller&apos;s switching output); 0 = amplifier disconnected" causality="input" variability="discrete">
      <Integer declaredType="Integer [0, 4]" start="3"/>
    </ScalarVariable>
    <ScalarVariable name="y[1]" valueReference="80" description="Interferometer 1 (1-3 along x, 4-6 along y, 7-9 along z), with white noise drawn once per 0.1 ms sample (sample floor(t / 0.1 ms)): the reading at a time is the same whatever steps, retries or restores led there" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Length"/>
    </ScalarVariable>
    <ScalarVariable name="y[2]" valueReference="81" description="Interferometer 2 (1-3 along x, 4-6 along y, 7-9 along z), with white noise drawn once per 0.1 ms sample (sample floor(t / 0.1 ms)): the reading at a time is the same whatever steps, retries or restores led there" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Length"/>
    </ScalarVariable>
    <ScalarVariable name="y[3]" valueReference="82" description="Interferometer 3 (1-3 along x, 4-6 along y, 7-9 along z), with white noise drawn once per 0.1 ms sample (sample floor(t / 0.1 ms)): the reading at a time is the same whatever steps, retries or restores led there" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Length"/>
    </ScalarVariable>
    <ScalarVariable name="y[4]" valueReference="83" description="Interferometer 4 (1-3 along x, 4-6 along y, 7-9 along z), with white noise drawn once per 0.1 ms sample (sample floor(t / 0.1 ms)): the reading at a time is the same whatever steps, retries or restores led there" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Length"/>
    </ScalarVariable>
    <ScalarVariable name="y[5]" valueReference="84" description="Interferometer 5 (1-3 along x, 4-6 along y, 7-9 along z), with white noise drawn once per 0.1 ms sample (sample floor(t / 0.1 ms)): the reading at a time is the same whatever steps, retries or restores led there" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Length"/>
    </ScalarVariable>
    <ScalarVariable name="y[6]" valueReference="85" description="Interferometer 6 (1-3 along x, 4-6 along y, 7-9 along z), with white noise drawn once per 0.1 ms sample (sample floor(t / 0.1 ms)): the reading at a time is the same whatever steps, retries or restores led there" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Length"/>
    </ScalarVariable>
    <ScalarVariable name="y[7]" valueReference="86" description="Interferometer 7 (1-3 along x, 4-6 along y, 7-9 along z), with white noise drawn once per 0.1 ms sample (sample floor(t / 0.1 ms)): the reading at a time is the same whatever steps, retries or restores led there" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Length"/>
    </ScalarVariable>
    <ScalarVariable name="y[8]" valueReference="87" description="Interferometer 8 (1-3 along x, 4-6 along y, 7-9 along z), with white noise drawn once per 0.1 ms sample (sample floor(t / 0.1 ms)): the reading at a time is the same whatever steps, retries or restores led there" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Length"/>
    </ScalarVariable>
    <ScalarVariable name="y[9]" valueReference="88" description="Interferometer 9 (1-3 along x, 4-6 along y, 7-9 along z), with white noise drawn once per 0.1 ms sample (sample floor(t / 0.1 ms)): the reading at a time is the same whatever steps, retries or restores led there" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Length"/>
    </ScalarVariable>
    <ScalarVariable name="zaux[1]" valueReference="89" description="Auxiliary z interferometer 1 of the 5x5 grid over the top mirror, with the noise of y (per 0.1 ms sample)" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Length"/>
    </ScalarVariable>
    <ScalarVariable name="zaux[2]" valueReference="90" description="Auxiliary z interferometer 2 of the 5x5 grid over the top mirror, with the noise of y (per 0.1 ms sample)" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Length"/>
    </ScalarVariable>
    <ScalarVariable name="zaux[3]" valueReference="91" description="Auxiliary z interferometer 3 of the 5x5 grid over the top mirror, with the noise of y (per 0.1 ms sample)" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Length"/>
    </ScalarVariable>
    <ScalarVariable name="zaux[4]" valueReference="92" description="Auxiliary z interferometer 4 of the 5x5 grid over the top mirror, with the noise of y (per 0.1 ms sample)" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Length"/>
    </ScalarVariable>
    <ScalarVariable name="zaux[5]" valueReference="93" description="Auxiliary z interferometer 5 of the 5x5 grid over the top mirror, with the noise of y (per 0.1 ms sample)" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Length"/>
    </ScalarVariable>
    <ScalarVariable name="zaux[6]" valueReference="94" description="Auxiliary z interferometer 6 of the 5x5 grid over the top mirror, with the noise of y (per 0.1 ms sample)" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Length"/>
    </ScalarVariable>
    <ScalarVariable name="zaux[7]" valueReference="95" description="Auxiliary z interferometer 7 of the 5x5 grid over the top mirror, with the noise of y (per 0.1 ms sample)" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Length"/>
    </ScalarVariable>
    <ScalarVariable name="zaux[8]" valueReference="96" description="Auxiliary z interferometer 8 of the 5x5 grid over the top mirror, with the noise of y (per 0.1 ms sample)" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Length"/>
    </ScalarVariable>
    <ScalarVariable name="zaux[9]" valueReference="97" description="Auxiliary z interferometer 9 of the 5x5 grid over the top mirror, with the noise of y (per 0.1 ms sample)" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Length"/>
    </ScalarVariable>
    <ScalarVariable name="zaux[10]" valueReference="98" description="Auxiliary z interferometer 10 of the 5x5 grid over the top mirror, with the noise of y (per 0.1 ms sample)" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Length"/>
    </ScalarVariable>
    <ScalarVariable name="zaux[11]" valueReference="99" description="Auxiliary z interferometer 11 of the 5x5 grid over the top mirror, with the noise of y (per 0.1 ms sample)" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Length"/>
    </ScalarVariable>
    <ScalarVariable name="zaux[12]" valueReference="100" description="Auxiliary z interferometer 12 of the 5x5 grid over the top mirror, with the noise of y (per 0.1 ms sample)" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Length"/>
    </ScalarVariable>
    <ScalarVariable name="zaux[13]" valueReference="101" description="Auxiliary z interferometer 13 of the 5x5 grid over the top mirror, with the noise of y (per 0.1 ms sample)" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Length"/>
    </ScalarVariable>
    <ScalarVariable name="zaux[14]" valueReference="102" description="Auxiliary z interferometer 14 of the 5x5 grid over the top mirror, with the noise of y (per 0.1 ms sample)" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Length"/>
    </ScalarVariable>
    <ScalarVariable name="zaux[15]" valueReference="103" description="Auxiliary z interferometer 15 of the 5x5 grid over the top mirror, with the noise of y (per 0.1 ms sample)" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Length"/>
    </ScalarVariable>
    <ScalarVariable name="zaux[16]" valueReference="104" description="Auxiliary z interferometer 16 of the 5x5 grid over the top mirror, with the noise of y (per 0.1 ms sample)" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Length"/>
    </ScalarVariable>
    <ScalarVariable name="zaux[17]" valueReference="105" description="Auxiliary z interferometer 17 of the 5x5 grid over the top mirror, with the noise of y (per 0.1 ms sample)" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Length"/>
    </ScalarVariable>
    <ScalarVariable name="zaux[18]" valueReference="106" description="Auxiliary z interferometer 18 of the 5x5 grid over the top mirror, with the noise of y (per 0.1 ms sample)" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Length"/>
    </ScalarVariable>
    <ScalarVariable name="zaux[19]" valueReference="107" description="Auxiliary z interferometer 19 of the 5x5 grid over the top mirror, with the noise of y (per 0.1 ms sample)" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Length"/>
    </ScalarVariable>
    <ScalarVariable name="zaux[20]" valueReference="108" description="Auxiliary z interferometer 20 of the 5x5 grid over the top mirror, with the noise of y (per 0.1 ms sample)" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Length"/>
    </ScalarVariable>
    <ScalarVariable name="zaux[21]" valueReference="109" description="Auxiliary z interferometer 21 of the 5x5 grid over the top mirror, with the noise of y (per 0.1 ms sample)" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Length"/>
    </ScalarVariable>
    <ScalarVariable name="zaux[22]" valueReference="110" description="Auxiliary z interferometer 22 of the 5x5 grid over the top mirror, with the noise of y (per 0.1 ms sample)" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Length"/>
    </ScalarVariable>
    <ScalarVariable name="zaux[23]" valueReference="111" description="Auxiliary z interferometer 23 of the 5x5 grid over the top mirror, with the noise of y (per 0.1 ms sample)" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Length"/>
    </ScalarVariable>
    <ScalarVariable name="zaux[24]" valueReference="112" description="Auxiliary z interferometer 24 of the 5x5 grid over the top mirror, with the noise of y (per 0.1 ms sample)" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Length"/>
    </ScalarVariable>
    <ScalarVariable name="zaux[25]" valueReference="113" description="Auxiliary z interferometer 25 of the 5x5 grid over the top mirror, with the noise of y (per 0.1 ms sample)" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Length"/>
    </ScalarVariable>
    <ScalarVariable name="q[1]" valueReference="114" description="True pose of the plate&apos;s centre of mass in the stator frame: x" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Length"/>
    </ScalarVariable>
    <ScalarVariable name="q[2]" valueReference="115" description="True pose of the plate&apos;s centre of mass in the stator frame: y" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Length"/>
    </ScalarVariable>
    <ScalarVariable name="q[3]" valueReference="116" description="True pose of the plate&apos;s centre of mass in the stator frame: z" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Length"/>
    </ScalarVariable>
    <ScalarVariable name="q[4]" valueReference="117" description="True pose of the plate&apos;s centre of mass in the stator frame: rotation chi about x" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Angle"/>
    </ScalarVariable>
    <ScalarVariable name="q[5]" valueReference="118" description="True pose of the plate&apos;s centre of mass in the stator frame: rotation psi about y" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Angle"/>
    </ScalarVariable>
    <ScalarVariable name="q[6]" valueReference="119" description="True pose of the plate&apos;s centre of mass in the stator frame: rotation zeta about z" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Angle"/>
    </ScalarVariable>
    <ScalarVariable name="qf[1]" valueReference="120" description="Modal coordinate of flexible mode 1 (mass-normalised)" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="ModalCoordinate"/>
    </ScalarVariable>
    <ScalarVariable name="qf[2]" valueReference="121" description="Modal coordinate of flexible mode 2 (mass-normalised)" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="ModalCoordinate"/>
    </ScalarVariable>
    <ScalarVariable name="qf[3]" valueReference="122" description="Modal coordinate of flexible mode 3 (mass-normalised)" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="ModalCoordinate"/>
    </ScalarVariable>
    <ScalarVariable name="qf[4]" valueReference="123" description="Modal coordinate of flexible mode 4 (mass-normalised)" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="ModalCoordinate"/>
    </ScalarVariable>
    <ScalarVariable name="qf[5]" valueReference="124" description="Modal coordinate of flexible mode 5 (mass-normalised)" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="ModalCoordinate"/>
    </ScalarVariable>
    <ScalarVariable name="qf[6]" valueReference="125" description="Modal coordinate of flexible mode 6 (mass-normalised)" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="ModalCoordinate"/>
    </ScalarVariable>
    <ScalarVariable name="qf[7]" valueReference="126" description="Modal coordinate of flexible mode 7 (mass-normalised)" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="ModalCoordinate"/>
    </ScalarVariable>
    <ScalarVariable name="qf[8]" valueReference="127" description="Modal coordinate of flexible mode 8 (mass-normalised)" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="ModalCoordinate"/>
    </ScalarVariable>
    <ScalarVariable name="qf[9]" valueReference="128" description="Modal coordinate of flexible mode 9 (mass-normalised)" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="ModalCoordinate"/>
    </ScalarVariable>
    <ScalarVariable name="W[1]" valueReference="129" description="True wrench from the coils about the centre of mass: Fx" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Force"/>
    </ScalarVariable>
    <ScalarVariable name="W[2]" valueReference="130" description="True wrench from the coils about the centre of mass: Fy" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Force"/>
    </ScalarVariable>
    <ScalarVariable name="W[3]" valueReference="131" description="True wrench from the coils about the centre of mass: Fz" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Force"/>
    </ScalarVariable>
    <ScalarVariable name="W[4]" valueReference="132" description="True wrench from the coils about the centre of mass: torque about x" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Torque"/>
    </ScalarVariable>
    <ScalarVariable name="W[5]" valueReference="133" description="True wrench from the coils about the centre of mass: torque about y" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Torque"/>
    </ScalarVariable>
    <ScalarVariable name="W[6]" valueReference="134" description="True wrench from the coils about the centre of mass: torque about z" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Torque"/>
    </ScalarVariable>
    <ScalarVariable name="Ff[1]" valueReference="135" description="True modal force on flexible mode 1, eq. (9)" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="ModalForce"/>
    </ScalarVariable>
    <ScalarVariable name="Ff[2]" valueReference="136" description="True modal force on flexible mode 2, eq. (9)" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="ModalForce"/>
    </ScalarVariable>
    <ScalarVariable name="Ff[3]" valueReference="137" description="True modal force on flexible mode 3, eq. (9)" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="ModalForce"/>
    </ScalarVariable>
    <ScalarVariable name="Ff[4]" valueReference="138" description="True modal force on flexible mode 4, eq. (9)" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="ModalForce"/>
    </ScalarVariable>
    <ScalarVariable name="Ff[5]" valueReference="139" description="True modal force on flexible mode 5, eq. (9)" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="ModalForce"/>
    </ScalarVariable>
    <ScalarVariable name="Ff[6]" valueReference="140" description="True modal force on flexible mode 6, eq. (9)" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="ModalForce"/>
    </ScalarVariable>
    <ScalarVariable name="Ff[7]" valueReference="141" description="True modal force on flexible mode 7, eq. (9)" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="ModalForce"/>
    </ScalarVariable>
    <ScalarVariable name="Ff[8]" valueReference="142" description="True modal force on flexible mode 8, eq. (9)" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="ModalForce"/>
    </ScalarVariable>
    <ScalarVariable name="Ff[9]" valueReference="143" description="True modal force on flexible mode 9, eq. (9)" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="ModalForce"/>
    </ScalarVariable>
    <ScalarVariable name="gap" valueReference="144" description="Smallest air gap between the magnets and the coil array top" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Length"/>
    </ScalarVariable>
    <ScalarVariable name="x0" valueReference="145" description="Initial x of the centre of mass" causality="parameter" variability="fixed" initial="exact">
      <Real declaredType="Length [-0.2, 0.2]" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="y0" valueReference="146" description="Initial y of the centre of mass" causality="parameter" variability="fixed" initial="exact">
      <Real declaredType="Length [-0.2, 0.2]" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="z0" valueReference="147" description="Initial z of the centre of mass" causality="parameter" variability="fixed" initial="exact">
      <Real declaredType="Length [0, 0.05]" start="0.007958543220431205"/>
    </ScalarVariable>
    <ScalarVariable name="seed" valueReference="148" description="Seed of the measurement noise and of the manufacturing scatter" causality="parameter" variability="fixed" initial="exact">
      <Integer start="1"/>
    </ScalarVariable>
    <ScalarVariable name="noise_lifm" valueReference="149" description="Interferometer white noise (y, zaux), RMS per 0.1 ms sample" causality="parameter" variability="fixed" initial="exact">
      <Real declaredType="Length [0, 0.000001]" start="0.0000000003"/>
    </ScalarVariable>
    <ScalarVariable name="zeta" valueReference="150" description="Modal damping ratio of the flexible modes" causality="parameter" variability="fixed" initial="exact">
      <Real declaredType="Dimensionless [0, 1]" start="0.01"/>
    </ScalarVariable>
    <ScalarVariable name="realism" valueReference="151" description="Differences between plant and controller model on (docs/design.md §3.7: magnet scatter, metrology offset, plate modulus and corner mass, amplifier bandwidth, multiplexer dead time); false = the nominal model, exactly the controller&apos;s" causality="parameter" variability="fixed" initial="exact">
      <Boolean start="false"/>
    </ScalarVariable>
    <ScalarVariable name="config" valueReference="152" description="JSON/TOML file overriding any default (empty: defaults)" causality="parameter" variability="fixed" initial="exact">
      <String start=""/>
    </ScalarVariable>
    <ScalarVariable name="realism_scale" valueReference="153" description="Factor on every magnitude of the realism (docs/design.md §3.7: magnet scatter sigmas, metrology offset, modulus error, corner mass, amplifier lag time constant, multiplexer dead time, metrology frame sway), applied after the config file; 0 = the nominal plant, 1 = as configured" causality="parameter" variability="fixed" initial="exact">
      <Real declaredType="Dimensionless [0, 100]" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="offset_meas[1]" valueReference="154" description="Eddy-current reading of the metrology frame&apos;s pose in the stator frame (the metrology offset; the controller&apos;s offset_meas), with noise (drawn per 0.1 ms sample) and quantised (config key offset_sensor): x" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Length"/>
    </ScalarVariable>
    <ScalarVariable name="offset_meas[2]" valueReference="155" description="Eddy-current reading of the metrology frame&apos;s pose in the stator frame (the metrology offset; the controller&apos;s offset_meas), with noise (drawn per 0.1 ms sample) and quantised (config key offset_sensor): y" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Length"/>
    </ScalarVariable>
    <ScalarVariable name="offset_meas[3]" valueReference="156" description="Eddy-current reading of the metrology frame&apos;s pose in the stator frame (the metrology offset; the controller&apos;s offset_meas), with noise (drawn per 0.1 ms sample) and quantised (config key offset_sensor): z" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Length"/>
    </ScalarVariable>
    <ScalarVariable name="offset_meas[4]" valueReference="157" description="Eddy-current reading of the metrology frame&apos;s pose in the stator frame (the metrology offset; the controller&apos;s offset_meas), with noise (drawn per 0.1 ms sample) and quantised (config key offset_sensor): rotation chi about x" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Angle"/>
    </ScalarVariable>
    <ScalarVariable name="offset_meas[5]" valueReference="158" description="Eddy-current reading of the metrology frame&apos;s pose in the stator frame (the metrology offset; the controller&apos;s offset_meas), with noise (drawn per 0.1 ms sample) and quantised (config key offset_sensor): rotation psi about y" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Angle"/>
    </ScalarVariable>
    <ScalarVariable name="offset_meas[6]" valueReference="159" description="Eddy-current reading of the metrology frame&apos;s pose in the stator frame (the metrology offset; the controller&apos;s offset_meas), with noise (drawn per 0.1 ms sample) and quantised (config key offset_sensor): rotation zeta about z" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Angle"/>
    </ScalarVariable>
    <ScalarVariable name="qm[1]" valueReference="160" description="True pose of the plate&apos;s centre of mass in the metrology frame (q through the metrology offset: the frame of y, of the controller&apos;s estimate and of its reference): x" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Length"/>
    </ScalarVariable>
    <ScalarVariable name="qm[2]" valueReference="161" description="True pose of the plate&apos;s centre of mass in the metrology frame (q through the metrology offset: the frame of y, of the controller&apos;s estimate and of its reference): y" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Length"/>
    </ScalarVariable>
    <ScalarVariable name="qm[3]" valueReference="162" description="True pose of the plate&apos;s centre of mass in the metrology frame (q through the metrology offset: the frame of y, of the controller&apos;s estimate and of its reference): z" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Length"/>
    </ScalarVariable>
    <ScalarVariable name="qm[4]" valueReference="163" description="True pose of the plate&apos;s centre of mass in the metrology frame (q through the metrology offset: the frame of y, of the controller&apos;s estimate and of its reference): rotation chi about x" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Angle"/>
    </ScalarVariable>
    <ScalarVariable name="qm[5]" valueReference="164" description="True pose of the plate&apos;s centre of mass in the metrology frame (q through the metrology offset: the frame of y, of the controller&apos;s estimate and of its reference): rotation psi about y" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Angle"/>
    </ScalarVariable>
    <ScalarVariable name="qm[6]" valueReference="165" description="True pose of the plate&apos;s centre of mass in the metrology frame (q through the metrology offset: the frame of y, of the controller&apos;s estimate and of its reference): rotation zeta about z" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Angle"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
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
      <Unknown index="117"/>
      <Unknown index="118"/>
      <Unknown index="119"/>
      <Unknown index="120"/>
      <Unknown index="121"/>
      <Unknown index="122"/>
      <Unknown index="123"/>
      <Unknown index="124"/>
      <Unknown index="125"/>
      <Unknown index="126"/>
      <Unknown index="127"/>
      <Unknown index="128"/>
      <Unknown index="129"/>
      <Unknown index="130"/>
      <Unknown index="131"/>
      <Unknown index="132"/>
      <Unknown index="133"/>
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
    </Outputs>
    <InitialUnknowns>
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
      <Unknown index="117"/>
      <Unknown index="118"/>
      <Unknown index="119"/>
      <Unknown index="120"/>
      <Unknown index="121"/>
      <Unknown index="122"/>
      <Unknown index="123"/>
      <Unknown index="124"/>
      <Unknown index="125"/>
      <Unknown index="126"/>
      <Unknown index="127"/>
      <Unknown index="128"/>
      <Unknown index="129"/>
      <Unknown index="130"/>
      <Unknown index="131"/>
      <Unknown index="132"/>
      <Unknown index="133"/>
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
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
