<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Mock" guid="{8c4e810f-3df3-4a00-8276-176fa3c9f000}"
  description="x' = u, y = k*u" generationTool="cosim-formation tests" numberOfEventIndicators="0"
  variableNamingConvention="structured">
  <CoSimulation modelIdentifier="mock2" canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUstate="true" canSerializeFMUstate="true"/>
  <UnitDefinitions>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
  </UnitDefinitions>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.01"/>
  <ModelVariables>
    <ScalarVariable name="u" valueReference="0" causality="input" variability="continuous" description="rate">
      <Real start="0" unit="m/s"/></ScalarVariable>
    <ScalarVariable name="x" valueReference="1" causality="output" variability="continuous" initial="calculated" description="integral of u">
      <Real unit="m"/></ScalarVariable>
    <ScalarVariable name="y" valueReference="2" causality="output" variability="continuous" initial="calculated" description="k*u">
      <Real unit="m/s"/></ScalarVariable>
    <ScalarVariable name="k" valueReference="3" causality="parameter" variability="fixed" initial="exact" description="gain">
      <Real start="2"/></ScalarVariable>
    <ScalarVariable name="x0" valueReference="4" causality="parameter" variability="fixed" initial="exact" description="initial x">
      <Real start="0" unit="m"/></ScalarVariable>
    <ScalarVariable name="fail_time" valueReference="5" causality="parameter" variability="fixed" initial="exact">
      <Real start="1e300" unit="s"/></ScalarVariable>
    <ScalarVariable name="discard_time" valueReference="6" causality="parameter" variability="fixed" initial="exact">
      <Real start="1e300" unit="s"/></ScalarVariable>
    <ScalarVariable name="steps" valueReference="7" causality="output" variability="discrete" initial="exact">
      <Integer start="0"/></ScalarVariable>
    <ScalarVariable name="tag" valueReference="8" causality="parameter" variability="fixed" initial="exact">
      <String start="none"/></ScalarVariable>
    <ScalarVariable name="on" valueReference="9" causality="parameter" variability="fixed" initial="exact">
      <Boolean start="true"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="2" dependencies=""/>
      <Unknown index="3" dependencies="1"/>
      <Unknown index="8" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="2" dependencies="5"/>
      <Unknown index="3" dependencies="1 4"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
