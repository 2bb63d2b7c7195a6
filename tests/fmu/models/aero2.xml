<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="AeroQuad" guid="{aero2-0000}"
  description="a quadcopter in the aerospace convention, own names" generationTool="hand-written test model"
  numberOfEventIndicators="0">
  <ModelExchange modelIdentifier="aero2"/>
  <UnitDefinitions><Unit name="N"/><Unit name="cm"/><Unit name="cm/s"/><Unit name="kg"/><Unit name="m"/><Unit name="m/s"/><Unit name="m/s2"/><Unit name="rad"/><Unit name="rad/s"/><Unit name="rad/s2"/></UnitDefinitions>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.01"/>
  <ModelVariables>
    <ScalarVariable name="north_cm" valueReference="0" causality="output" variability="continuous" initial="calculated"><Real unit="cm"/></ScalarVariable>
    <ScalarVariable name="v_north" valueReference="1" causality="output" variability="continuous" initial="calculated"><Real unit="m/s"/></ScalarVariable>
    <ScalarVariable name="east" valueReference="2" causality="output" variability="continuous" initial="calculated"><Real unit="m"/></ScalarVariable>
    <ScalarVariable name="v_east" valueReference="3" causality="output" variability="continuous" initial="calculated"><Real unit="m/s"/></ScalarVariable>
    <ScalarVariable name="alt" valueReference="4" causality="output" variability="continuous" initial="calculated"><Real unit="m"/></ScalarVariable>
    <ScalarVariable name="v_up" valueReference="5" causality="output" variability="continuous" initial="calculated"><Real unit="m/s"/></ScalarVariable>
    <ScalarVariable name="yaw" valueReference="6" causality="output" variability="continuous" initial="calculated"><Real unit="rad"/></ScalarVariable>
    <ScalarVariable name="yaw_rate" valueReference="7" causality="output" variability="continuous" initial="calculated"><Real unit="rad/s"/></ScalarVariable>
    <ScalarVariable name="pitch" valueReference="8" causality="output" variability="continuous" initial="calculated"><Real unit="rad"/></ScalarVariable>
    <ScalarVariable name="pitch_rate" valueReference="9" causality="output" variability="continuous" initial="calculated"><Real unit="rad/s"/></ScalarVariable>
    <ScalarVariable name="roll" valueReference="10" causality="output" variability="continuous" initial="calculated"><Real unit="rad"/></ScalarVariable>
    <ScalarVariable name="roll_rate" valueReference="11" causality="output" variability="continuous" initial="calculated"><Real unit="rad/s"/></ScalarVariable>
    <ScalarVariable name="der(north_cm)" valueReference="12" causality="local" variability="continuous" initial="calculated"><Real unit="cm/s" derivative="1"/></ScalarVariable>
    <ScalarVariable name="der(v_north)" valueReference="13" causality="local" variability="continuous" initial="calculated"><Real unit="m/s2" derivative="2"/></ScalarVariable>
    <ScalarVariable name="der(east)" valueReference="14" causality="local" variability="continuous" initial="calculated"><Real unit="m/s" derivative="3"/></ScalarVariable>
    <ScalarVariable name="der(v_east)" valueReference="15" causality="local" variability="continuous" initial="calculated"><Real unit="m/s2" derivative="4"/></ScalarVariable>
    <ScalarVariable name="der(alt)" valueReference="16" causality="local" variability="continuous" initial="calculated"><Real unit="m/s" derivative="5"/></ScalarVariable>
    <ScalarVariable name="der(v_up)" valueReference="17" causality="local" variability="continuous" initial="calculated"><Real unit="m/s2" derivative="6"/></ScalarVariable>
    <ScalarVariable name="der(yaw)" valueReference="18" causality="local" variability="continuous" initial="calculated"><Real unit="rad/s" derivative="7"/></ScalarVariable>
    <ScalarVariable name="der(yaw_rate)" valueReference="19" causality="local" variability="continuous" initial="calculated"><Real unit="rad/s2" derivative="8"/></ScalarVariable>
    <ScalarVariable name="der(pitch)" valueReference="20" causality="local" variability="continuous" initial="calculated"><Real unit="rad/s" derivative="9"/></ScalarVariable>
    <ScalarVariable name="der(pitch_rate)" valueReference="21" causality="local" variability="continuous" initial="calculated"><Real unit="rad/s2" derivative="10"/></ScalarVariable>
    <ScalarVariable name="der(roll)" valueReference="22" causality="local" variability="continuous" initial="calculated"><Real unit="rad/s" derivative="11"/></ScalarVariable>
    <ScalarVariable name="der(roll_rate)" valueReference="23" causality="local" variability="continuous" initial="calculated"><Real unit="rad/s2" derivative="12"/></ScalarVariable>
    <ScalarVariable name="thrust" valueReference="24" causality="input" variability="continuous"><Real unit="N" start="0"/></ScalarVariable>
    <ScalarVariable name="yaw_acc" valueReference="25" causality="input" variability="continuous"><Real unit="rad/s2" start="0"/></ScalarVariable>
    <ScalarVariable name="pitch_acc" valueReference="26" causality="input" variability="continuous"><Real unit="rad/s2" start="0"/></ScalarVariable>
    <ScalarVariable name="roll_acc" valueReference="27" causality="input" variability="continuous"><Real unit="rad/s2" start="0"/></ScalarVariable>
    <ScalarVariable name="mass" valueReference="28" causality="parameter" variability="fixed" initial="exact"><Real unit="kg" start="1"/></ScalarVariable>
    <ScalarVariable name="grav" valueReference="29" causality="parameter" variability="fixed" initial="exact"><Real unit="m/s2" start="9.81"/></ScalarVariable>
    <ScalarVariable name="north0_cm" valueReference="30" causality="parameter" variability="fixed" initial="exact"><Real unit="cm" start="0"/></ScalarVariable>
    <ScalarVariable name="east0" valueReference="31" causality="parameter" variability="fixed" initial="exact"><Real unit="m" start="0"/></ScalarVariable>
    <ScalarVariable name="alt0" valueReference="32" causality="parameter" variability="fixed" initial="exact"><Real unit="m" start="10"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="1" dependencies=""/>
      <Unknown index="2" dependencies=""/>
      <Unknown index="3" dependencies=""/>
      <Unknown index="4" dependencies=""/>
      <Unknown index="5" dependencies=""/>
      <Unknown index="6" dependencies=""/>
      <Unknown index="7" dependencies=""/>
      <Unknown index="8" dependencies=""/>
      <Unknown index="9" dependencies=""/>
      <Unknown index="10" dependencies=""/>
      <Unknown index="11" dependencies=""/>
      <Unknown index="12" dependencies=""/>
    </Outputs>
    <Derivatives>
      <Unknown index="13" dependencies="2"/>
      <Unknown index="14" dependencies="9 10 11 25"/>
      <Unknown index="15" dependencies="4"/>
      <Unknown index="16" dependencies="9 11 25"/>
      <Unknown index="17" dependencies="6"/>
      <Unknown index="18" dependencies="9 11 25"/>
      <Unknown index="19" dependencies="8"/>
      <Unknown index="20" dependencies="26"/>
      <Unknown index="21" dependencies="10"/>
      <Unknown index="22" dependencies="27"/>
      <Unknown index="23" dependencies="12"/>
      <Unknown index="24" dependencies="28"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="1"/>
      <Unknown index="2"/>
      <Unknown index="3"/>
      <Unknown index="4"/>
      <Unknown index="5"/>
      <Unknown index="6"/>
      <Unknown index="7"/>
      <Unknown index="8"/>
      <Unknown index="9"/>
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
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
