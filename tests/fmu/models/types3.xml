<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Types3" instantiationToken="{types3-0000}"
  description="every FMI 3.0 type and arrays" generationTool="hand-written test model">
  <CoSimulation modelIdentifier="types3" canHandleVariableCommunicationStepSize="true"/>
  <TypeDefinitions>
    <EnumerationType name="Mode"><Item name="a" value="1"/><Item name="b" value="2"/><Item name="c" value="3"/></EnumerationType>
  </TypeDefinitions>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.1"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="u" valueReference="1" causality="input" start="0"/>
    <Float64 name="x" valueReference="2" causality="output"/>
    <Float32 name="f32" valueReference="3" causality="output"/>
    <Int8 name="i8" valueReference="4" causality="output" variability="discrete"/>
    <UInt8 name="u8" valueReference="5" causality="output" variability="discrete"/>
    <Int16 name="i16" valueReference="6" causality="output" variability="discrete"/>
    <UInt16 name="u16" valueReference="7" causality="output" variability="discrete"/>
    <Int32 name="i32" valueReference="8" causality="output" variability="discrete"/>
    <UInt32 name="u32" valueReference="9" causality="output" variability="discrete"/>
    <Int64 name="i64" valueReference="10" causality="output" variability="discrete"/>
    <UInt64 name="u64" valueReference="11" causality="output" variability="discrete"/>
    <Boolean name="b" valueReference="12" causality="output" variability="discrete"/>
    <String name="s" valueReference="13" causality="output" variability="discrete"/>
    <Binary name="bin" valueReference="14" causality="output" variability="discrete"/>
    <Enumeration name="e" valueReference="15" declaredType="Mode" causality="output" variability="discrete"/>
    <Float64 name="a" valueReference="16" causality="output"><Dimension start="2"/><Dimension start="3"/></Float64>
    <UInt64 name="n" valueReference="17" causality="structuralParameter" variability="fixed" start="3"/>
    <Float64 name="v" valueReference="18" causality="output"><Dimension valueReference="17"/></Float64>
    <Int32 name="ki" valueReference="19" causality="input" variability="discrete" start="0"/>
    <Int32 name="ko" valueReference="20" causality="output" variability="discrete"/>
    <Boolean name="bi" valueReference="21" causality="input" variability="discrete" start="false"/>
    <Boolean name="bo" valueReference="22" causality="output" variability="discrete"/>
    <Float64 name="stop_at" valueReference="23" causality="parameter" variability="fixed" start="1e300"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="2" dependencies=""/><Output valueReference="3" dependencies=""/><Output valueReference="4" dependencies=""/>
    <Output valueReference="5" dependencies=""/><Output valueReference="6" dependencies=""/><Output valueReference="7" dependencies=""/>
    <Output valueReference="8" dependencies=""/><Output valueReference="9" dependencies=""/><Output valueReference="10" dependencies=""/>
    <Output valueReference="11" dependencies=""/><Output valueReference="12" dependencies=""/><Output valueReference="13" dependencies=""/>
    <Output valueReference="14" dependencies=""/><Output valueReference="15" dependencies=""/><Output valueReference="16" dependencies=""/>
    <Output valueReference="18" dependencies=""/><Output valueReference="20" dependencies="19"/>
    <Output valueReference="22" dependencies="21"/>
  </ModelStructure>
</fmiModelDescription>
