<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Faulty3" instantiationToken="{faulty3-0000}"
  description="crashes, hangs or ends the simulation when asked" generationTool="hand-written test model">
  <CoSimulation modelIdentifier="faulty3" canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUState="true" canSerializeFMUState="true"/>
  <DefaultExperiment startTime="0" stopTime="10" stepSize="0.2"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="u" valueReference="1" causality="input" start="0"/>
    <Float64 name="x" valueReference="2" causality="output"/>
    <Float64 name="level" valueReference="3" causality="output" variability="discrete"/>
    <Float64 name="fault_at" valueReference="4" causality="parameter" variability="fixed" start="1e300"/>
    <Float64 name="stop_count" valueReference="5" causality="parameter" variability="fixed" start="1e300"/>
    <Int32 name="counter" valueReference="6" causality="output" variability="discrete"/>
    <Int32 name="fault" valueReference="7" causality="parameter" variability="fixed" start="0"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="2"/>
    <Output valueReference="3"/>
    <Output valueReference="6"/>
  </ModelStructure>
</fmiModelDescription>
