<?xml version="1.0" encoding="UTF-8"?>
<!-- Hand-kept: value references and defaults must agree with config.h and co_sim/fmu_variables.py (tests/test_fmu_build.py checks). -->
<fmiModelDescription fmiVersion="2.0" modelName="odin" guid="{04b272b9-28bb-4aae-b2b9-f133cdaeffb3}" description="ODIN AUV plant (Podder and Sarkar 2001) with eight thrusters: saturation, lag, partial loss, fault modes and motor currents" version="0.1.0" generationTool="odin-ftc-cosim (hand-written)" variableNamingConvention="structured" numberOfEventIndicators="0">
  <ModelExchange modelIdentifier="odin" completedIntegratorStepNotNeeded="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false">
    <SourceFiles>
      <File name="model.c"/>
      <File name="variables.c"/>
      <File name="fmu.c"/>
      <File name="fmi2.c"/>
    </SourceFiles>
  </ModelExchange>
  <CoSimulation modelIdentifier="odin" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false">
    <SourceFiles>
      <File name="model.c"/>
      <File name="variables.c"/>
      <File name="fmu.c"/>
      <File name="fmi2.c"/>
    </SourceFiles>
  </CoSimulation>
  <UnitDefinitions>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="rad"><BaseUnit rad="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="rad/s"><BaseUnit s="-1" rad="1"/></Unit>
    <Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
    <Unit name="rad/s2"><BaseUnit s="-2" rad="1"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
    <Unit name="kg"><BaseUnit kg="1"/></Unit>
    <Unit name="kg/m3"><BaseUnit kg="1" m="-3"/></Unit>
    <Unit name="N"><BaseUnit kg="1" m="1" s="-2"/></Unit>
    <Unit name="N/s"><BaseUnit kg="1" m="1" s="-3"/></Unit>
    <Unit name="A"><BaseUnit A="1"/></Unit>
    <Unit name="A/N"><BaseUnit kg="-1" m="-1" s="2" A="1"/></Unit>
    <Unit name="N.s2/m2"><BaseUnit kg="1" m="-1"/></Unit>
    <Unit name="N.s/m"><BaseUnit kg="1" s="-1"/></Unit>
    <Unit name="N.m.s2"><BaseUnit kg="1" m="2"/></Unit>
    <Unit name="N.m.s"><BaseUnit kg="1" m="2" s="-1"/></Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents" description="mode changes and other debug messages (only with loggingOn)"/>
    <Category name="logStatusWarning" description="warnings"/>
    <Category name="logStatusDiscard" description="discarded steps"/>
    <Category name="logStatusError" description="errors"/>
    <Category name="logStatusFatal" description="fatal errors"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="3" stepSize="0.01"/>
  <ModelVariables>
    <!-- 1 --><ScalarVariable name="thrust_cmd[1]" valueReference="1" description="commanded force of thruster 1" causality="input" variability="continuous">
      <Real unit="N" start="0.0"/>
    </ScalarVariable>
    <!-- 2 --><ScalarVariable name="thrust_cmd[2]" valueReference="2" description="commanded force of thruster 2" causality="input" variability="continuous">
      <Real unit="N" start="0.0"/>
    </ScalarVariable>
    <!-- 3 --><ScalarVariable name="thrust_cmd[3]" valueReference="3" description="commanded force of thruster 3" causality="input" variability="continuous">
      <Real unit="N" start="0.0"/>
    </ScalarVariable>
    <!-- 4 --><ScalarVariable name="thrust_cmd[4]" valueReference="4" description="commanded force of thruster 4" causality="input" variability="continuous">
      <Real unit="N" start="0.0"/>
    </ScalarVariable>
    <!-- 5 --><ScalarVariable name="thrust_cmd[5]" valueReference="5" description="commanded force of thruster 5" causality="input" variability="continuous">
      <Real unit="N" start="0.0"/>
    </ScalarVariable>
    <!-- 6 --><ScalarVariable name="thrust_cmd[6]" valueReference="6" description="commanded force of thruster 6" causality="input" variability="continuous">
      <Real unit="N" start="0.0"/>
    </ScalarVariable>
    <!-- 7 --><ScalarVariable name="thrust_cmd[7]" valueReference="7" description="commanded force of thruster 7" causality="input" variability="continuous">
      <Real unit="N" start="0.0"/>
    </ScalarVariable>
    <!-- 8 --><ScalarVariable name="thrust_cmd[8]" valueReference="8" description="commanded force of thruster 8" causality="input" variability="continuous">
      <Real unit="N" start="0.0"/>
    </ScalarVariable>
    <!-- 9 --><ScalarVariable name="efficiency[1]" valueReference="9" description="delivered fraction of thruster 1 (partial loss)" causality="input" variability="continuous">
      <Real min="0.0" max="1.0" start="1.0"/>
    </ScalarVariable>
    <!-- 10 --><ScalarVariable name="efficiency[2]" valueReference="10" description="delivered fraction of thruster 2 (partial loss)" causality="input" variability="continuous">
      <Real min="0.0" max="1.0" start="1.0"/>
    </ScalarVariable>
    <!-- 11 --><ScalarVariable name="efficiency[3]" valueReference="11" description="delivered fraction of thruster 3 (partial loss)" causality="input" variability="continuous">
      <Real min="0.0" max="1.0" start="1.0"/>
    </ScalarVariable>
    <!-- 12 --><ScalarVariable name="efficiency[4]" valueReference="12" description="delivered fraction of thruster 4 (partial loss)" causality="input" variability="continuous">
      <Real min="0.0" max="1.0" start="1.0"/>
    </ScalarVariable>
    <!-- 13 --><ScalarVariable name="efficiency[5]" valueReference="13" description="delivered fraction of thruster 5 (partial loss)" causality="input" variability="continuous">
      <Real min="0.0" max="1.0" start="1.0"/>
    </ScalarVariable>
    <!-- 14 --><ScalarVariable name="efficiency[6]" valueReference="14" description="delivered fraction of thruster 6 (partial loss)" causality="input" variability="continuous">
      <Real min="0.0" max="1.0" start="1.0"/>
    </ScalarVariable>
    <!-- 15 --><ScalarVariable name="efficiency[7]" valueReference="15" description="delivered fraction of thruster 7 (partial loss)" causality="input" variability="continuous">
      <Real min="0.0" max="1.0" start="1.0"/>
    </ScalarVariable>
    <!-- 16 --><ScalarVariable name="efficiency[8]" valueReference="16" description="delivered fraction of thruster 8 (partial loss)" causality="input" variability="continuous">
      <Real min="0.0" max="1.0" start="1.0"/>
    </ScalarVariable>
    <!-- 17 --><ScalarVariable name="fault[1]" valueReference="17" description="fault mode of thruster 1: 0 healthy, 1 lost propeller, 2 jammed" causality="input" variability="discrete">
      <Integer min="0" max="2" start="0"/>
    </ScalarVariable>
    <!-- 18 --><ScalarVariable name="fault[2]" valueReference="18" description="fault mode of thruster 2: 0 healthy, 1 lost propeller, 2 jammed" causality="input" variability="discrete">
      <Integer min="0" max="2" start="0"/>
    </ScalarVariable>
    <!-- 19 --><ScalarVariable name="fault[3]" valueReference="19" description="fault mode of thruster 3: 0 healthy, 1 lost propeller, 2 jammed" causality="input" variability="discrete">
      <Integer min="0" max="2" start="0"/>
    </ScalarVariable>
    <!-- 20 --><ScalarVariable name="fault[4]" valueReference="20" description="fault mode of thruster 4: 0 healthy, 1 lost propeller, 2 jammed" causality="input" variability="discrete">
      <Integer min="0" max="2" start="0"/>
    </ScalarVariable>
    <!-- 21 --><ScalarVariable name="fault[5]" valueReference="21" description="fault mode of thruster 5: 0 healthy, 1 lost propeller, 2 jammed" causality="input" variability="discrete">
      <Integer min="0" max="2" start="0"/>
    </ScalarVariable>
    <!-- 22 --><ScalarVariable name="fault[6]" valueReference="22" description="fault mode of thruster 6: 0 healthy, 1 lost propeller, 2 jammed" causality="input" variability="discrete">
      <Integer min="0" max="2" start="0"/>
    </ScalarVariable>
    <!-- 23 --><ScalarVariable name="fault[7]" valueReference="23" description="fault mode of thruster 7: 0 healthy, 1 lost propeller, 2 jammed" causality="input" variability="discrete">
      <Integer min="0" max="2" start="0"/>
    </ScalarVariable>
    <!-- 24 --><ScalarVariable name="fault[8]" valueReference="24" description="fault mode of thruster 8: 0 healthy, 1 lost propeller, 2 jammed" causality="input" variability="discrete">
      <Integer min="0" max="2" start="0"/>
    </ScalarVariable>
    <!-- 25 --><ScalarVariable name="eta[1]" valueReference="25" description="pose, NED frame: x (north)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 26 --><ScalarVariable name="eta[2]" valueReference="26" description="pose, NED frame: y (east)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 27 --><ScalarVariable name="eta[3]" valueReference="27" description="pose, NED frame: z (down)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 28 --><ScalarVariable name="eta[4]" valueReference="28" description="pose, NED frame: phi (roll)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- 29 --><ScalarVariable name="eta[5]" valueReference="29" description="pose, NED frame: theta (pitch)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- 30 --><ScalarVariable name="eta[6]" valueReference="30" description="pose, NED frame: psi (yaw)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- 31 --><ScalarVariable name="nu[1]" valueReference="31" description="body-frame velocity: u (surge)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- 32 --><ScalarVariable name="nu[2]" valueReference="32" description="body-frame velocity: v (sway)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- 33 --><ScalarVariable name="nu[3]" valueReference="33" description="body-frame velocity: w (heave)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- 34 --><ScalarVariable name="nu[4]" valueReference="34" description="body-frame velocity: p (roll rate)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- 35 --><ScalarVariable name="nu[5]" valueReference="35" description="body-frame velocity: q (pitch rate)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- 36 --><ScalarVariable name="nu[6]" valueReference="36" description="body-frame velocity: r (yaw rate)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- 37 --><ScalarVariable name="thrust[1]" valueReference="37" description="force delivered by thruster 1" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 38 --><ScalarVariable name="thrust[2]" valueReference="38" description="force delivered by thruster 2" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 39 --><ScalarVariable name="thrust[3]" valueReference="39" description="force delivered by thruster 3" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 40 --><ScalarVariable name="thrust[4]" valueReference="40" description="force delivered by thruster 4" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 41 --><ScalarVariable name="thrust[5]" valueReference="41" description="force delivered by thruster 5" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 42 --><ScalarVariable name="thrust[6]" valueReference="42" description="force delivered by thruster 6" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 43 --><ScalarVariable name="thrust[7]" valueReference="43" description="force delivered by thruster 7" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 44 --><ScalarVariable name="thrust[8]" valueReference="44" description="force delivered by thruster 8" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 45 --><ScalarVariable name="current[1]" valueReference="45" description="motor current of thruster 1" causality="output" variability="continuous" initial="calculated">
      <Real unit="A"/>
    </ScalarVariable>
    <!-- 46 --><ScalarVariable name="current[2]" valueReference="46" description="motor current of thruster 2" causality="output" variability="continuous" initial="calculated">
      <Real unit="A"/>
    </ScalarVariable>
    <!-- 47 --><ScalarVariable name="current[3]" valueReference="47" description="motor current of thruster 3" causality="output" variability="continuous" initial="calculated">
      <Real unit="A"/>
    </ScalarVariable>
    <!-- 48 --><ScalarVariable name="current[4]" valueReference="48" description="motor current of thruster 4" causality="output" variability="continuous" initial="calculated">
      <Real unit="A"/>
    </ScalarVariable>
    <!-- 49 --><ScalarVariable name="current[5]" valueReference="49" description="motor current of thruster 5" causality="output" variability="continuous" initial="calculated">
      <Real unit="A"/>
    </ScalarVariable>
    <!-- 50 --><ScalarVariable name="current[6]" valueReference="50" description="motor current of thruster 6" causality="output" variability="continuous" initial="calculated">
      <Real unit="A"/>
    </ScalarVariable>
    <!-- 51 --><ScalarVariable name="current[7]" valueReference="51" description="motor current of thruster 7" causality="output" variability="continuous" initial="calculated">
      <Real unit="A"/>
    </ScalarVariable>
    <!-- 52 --><ScalarVariable name="current[8]" valueReference="52" description="motor current of thruster 8" causality="output" variability="continuous" initial="calculated">
      <Real unit="A"/>
    </ScalarVariable>
    <!-- 53 --><ScalarVariable name="eta0[1]" valueReference="53" description="initial pose: x (north)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <!-- 54 --><ScalarVariable name="eta0[2]" valueReference="54" description="initial pose: y (east)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <!-- 55 --><ScalarVariable name="eta0[3]" valueReference="55" description="initial pose: z (down)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <!-- 56 --><ScalarVariable name="eta0[4]" valueReference="56" description="initial pose: phi (roll)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- 57 --><ScalarVariable name="eta0[5]" valueReference="57" description="initial pose: theta (pitch)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- 58 --><ScalarVariable name="eta0[6]" valueReference="58" description="initial pose: psi (yaw)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- 59 --><ScalarVariable name="nu0[1]" valueReference="59" description="initial body velocity: u (surge)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s" start="0.0"/>
    </ScalarVariable>
    <!-- 60 --><ScalarVariable name="nu0[2]" valueReference="60" description="initial body velocity: v (sway)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s" start="0.0"/>
    </ScalarVariable>
    <!-- 61 --><ScalarVariable name="nu0[3]" valueReference="61" description="initial body velocity: w (heave)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s" start="0.0"/>
    </ScalarVariable>
    <!-- 62 --><ScalarVariable name="nu0[4]" valueReference="62" description="initial body velocity: p (roll rate)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <!-- 63 --><ScalarVariable name="nu0[5]" valueReference="63" description="initial body velocity: q (pitch rate)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <!-- 64 --><ScalarVariable name="nu0[6]" valueReference="64" description="initial body velocity: r (yaw rate)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <!-- 65 --><ScalarVariable name="r" valueReference="65" description="hull radius" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.31"/>
    </ScalarVariable>
    <!-- 66 --><ScalarVariable name="m" valueReference="66" description="mass" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" start="125.0"/>
    </ScalarVariable>
    <!-- 67 --><ScalarVariable name="zG" valueReference="67" description="centre of gravity below the geometric centre (body z)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.05"/>
    </ScalarVariable>
    <!-- 68 --><ScalarVariable name="rho" valueReference="68" description="water density" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg/m3" start="1000.0"/>
    </ScalarVariable>
    <!-- 69 --><ScalarVariable name="rho_v" valueReference="69" description="mean density of the vehicle" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg/m3" start="965.0"/>
    </ScalarVariable>
    <!-- 70 --><ScalarVariable name="g" valueReference="70" description="gravity" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s2" start="9.81"/>
    </ScalarVariable>
    <!-- 71 --><ScalarVariable name="dt1" valueReference="71" description="translational quadratic damping" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.s2/m2" min="0.0" start="148.0"/>
    </ScalarVariable>
    <!-- 72 --><ScalarVariable name="dt2" valueReference="72" description="translational linear damping" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.s/m" min="0.0" start="100.0"/>
    </ScalarVariable>
    <!-- 73 --><ScalarVariable name="d1" valueReference="73" description="angular quadratic damping" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m.s2" min="0.0" start="280.0"/>
    </ScalarVariable>
    <!-- 74 --><ScalarVariable name="d2" valueReference="74" description="angular linear damping" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m.s" min="0.0" start="230.0"/>
    </ScalarVariable>
    <!-- 75 --><ScalarVariable name="R" valueReference="75" description="lever arm of the vertical thrusters" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.381"/>
    </ScalarVariable>
    <!-- 76 --><ScalarVariable name="Rz" valueReference="76" description="lever arm of the horizontal thrusters" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.508"/>
    </ScalarVariable>
    <!-- 77 --><ScalarVariable name="thrust_max" valueReference="77" description="saturation of each thruster" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N" start="40.0"/>
    </ScalarVariable>
    <!-- 78 --><ScalarVariable name="thrust_tau" valueReference="78" description="first-order thruster lag time constant (0: ideal thruster)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" min="0.0" start="0.0"/>
    </ScalarVariable>
    <!-- 79 --><ScalarVariable name="I_idle" valueReference="79" description="motor idle current" causality="parameter" variability="fixed" initial="exact">
      <Real unit="A" min="0.0" start="0.2"/>
    </ScalarVariable>
    <!-- 80 --><ScalarVariable name="k_I" valueReference="80" description="motor current per newton of effort" causality="parameter" variability="fixed" initial="exact">
      <Real unit="A/N" min="0.0" start="0.1"/>
    </ScalarVariable>
    <!-- 81 --><ScalarVariable name="I_stall" valueReference="81" description="motor current of a jammed thruster" causality="parameter" variability="fixed" initial="exact">
      <Real unit="A" min="0.0" start="8.0"/>
    </ScalarVariable>
    <!-- 82 --><ScalarVariable name="internal_step" valueReference="82" description="Co-Simulation: step of the internal fixed-step RK4 solver" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" start="0.001"/>
    </ScalarVariable>
    <!-- 83 --><ScalarVariable name="der(eta[1])" valueReference="83" description="time derivative of eta[1]" causality="local" variability="continuous" initial="calculated">
      <Real unit="m/s" derivative="25"/>
    </ScalarVariable>
    <!-- 84 --><ScalarVariable name="der(eta[2])" valueReference="84" description="time derivative of eta[2]" causality="local" variability="continuous" initial="calculated">
      <Real unit="m/s" derivative="26"/>
    </ScalarVariable>
    <!-- 85 --><ScalarVariable name="der(eta[3])" valueReference="85" description="time derivative of eta[3]" causality="local" variability="continuous" initial="calculated">
      <Real unit="m/s" derivative="27"/>
    </ScalarVariable>
    <!-- 86 --><ScalarVariable name="der(eta[4])" valueReference="86" description="time derivative of eta[4]" causality="local" variability="continuous" initial="calculated">
      <Real unit="rad/s" derivative="28"/>
    </ScalarVariable>
    <!-- 87 --><ScalarVariable name="der(eta[5])" valueReference="87" description="time derivative of eta[5]" causality="local" variability="continuous" initial="calculated">
      <Real unit="rad/s" derivative="29"/>
    </ScalarVariable>
    <!-- 88 --><ScalarVariable name="der(eta[6])" valueReference="88" description="time derivative of eta[6]" causality="local" variability="continuous" initial="calculated">
      <Real unit="rad/s" derivative="30"/>
    </ScalarVariable>
    <!-- 89 --><ScalarVariable name="der(nu[1])" valueReference="89" description="time derivative of nu[1]" causality="local" variability="continuous" initial="calculated">
      <Real unit="m/s2" derivative="31"/>
    </ScalarVariable>
    <!-- 90 --><ScalarVariable name="der(nu[2])" valueReference="90" description="time derivative of nu[2]" causality="local" variability="continuous" initial="calculated">
      <Real unit="m/s2" derivative="32"/>
    </ScalarVariable>
    <!-- 91 --><ScalarVariable name="der(nu[3])" valueReference="91" description="time derivative of nu[3]" causality="local" variability="continuous" initial="calculated">
      <Real unit="m/s2" derivative="33"/>
    </ScalarVariable>
    <!-- 92 --><ScalarVariable name="der(nu[4])" valueReference="92" description="time derivative of nu[4]" causality="local" variability="continuous" initial="calculated">
      <Real unit="rad/s2" derivative="34"/>
    </ScalarVariable>
    <!-- 93 --><ScalarVariable name="der(nu[5])" valueReference="93" description="time derivative of nu[5]" causality="local" variability="continuous" initial="calculated">
      <Real unit="rad/s2" derivative="35"/>
    </ScalarVariable>
    <!-- 94 --><ScalarVariable name="der(nu[6])" valueReference="94" description="time derivative of nu[6]" causality="local" variability="continuous" initial="calculated">
      <Real unit="rad/s2" derivative="36"/>
    </ScalarVariable>
    <!-- 95 --><ScalarVariable name="thrust_lag[1]" valueReference="95" description="effort of thruster 1 behind its first-order lag; a constant, unused state when thrust_tau = 0" causality="local" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 96 --><ScalarVariable name="thrust_lag[2]" valueReference="96" description="effort of thruster 2 behind its first-order lag; a constant, unused state when thrust_tau = 0" causality="local" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 97 --><ScalarVariable name="thrust_lag[3]" valueReference="97" description="effort of thruster 3 behind its first-order lag; a constant, unused state when thrust_tau = 0" causality="local" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 98 --><ScalarVariable name="thrust_lag[4]" valueReference="98" description="effort of thruster 4 behind its first-order lag; a constant, unused state when thrust_tau = 0" causality="local" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 99 --><ScalarVariable name="thrust_lag[5]" valueReference="99" description="effort of thruster 5 behind its first-order lag; a constant, unused state when thrust_tau = 0" causality="local" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 100 --><ScalarVariable name="thrust_lag[6]" valueReference="100" description="effort of thruster 6 behind its first-order lag; a constant, unused state when thrust_tau = 0" causality="local" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 101 --><ScalarVariable name="thrust_lag[7]" valueReference="101" description="effort of thruster 7 behind its first-order lag; a constant, unused state when thrust_tau = 0" causality="local" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 102 --><ScalarVariable name="thrust_lag[8]" valueReference="102" description="effort of thruster 8 behind its first-order lag; a constant, unused state when thrust_tau = 0" causality="local" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 103 --><ScalarVariable name="der(thrust_lag[1])" valueReference="103" description="time derivative of thrust_lag[1] (0 when thrust_tau = 0)" causality="local" variability="continuous" initial="calculated">
      <Real unit="N/s" derivative="95"/>
    </ScalarVariable>
    <!-- 104 --><ScalarVariable name="der(thrust_lag[2])" valueReference="104" description="time derivative of thrust_lag[2] (0 when thrust_tau = 0)" causality="local" variability="continuous" initial="calculated">
      <Real unit="N/s" derivative="96"/>
    </ScalarVariable>
    <!-- 105 --><ScalarVariable name="der(thrust_lag[3])" valueReference="105" description="time derivative of thrust_lag[3] (0 when thrust_tau = 0)" causality="local" variability="continuous" initial="calculated">
      <Real unit="N/s" derivative="97"/>
    </ScalarVariable>
    <!-- 106 --><ScalarVariable name="der(thrust_lag[4])" valueReference="106" description="time derivative of thrust_lag[4] (0 when thrust_tau = 0)" causality="local" variability="continuous" initial="calculated">
      <Real unit="N/s" derivative="98"/>
    </ScalarVariable>
    <!-- 107 --><ScalarVariable name="der(thrust_lag[5])" valueReference="107" description="time derivative of thrust_lag[5] (0 when thrust_tau = 0)" causality="local" variability="continuous" initial="calculated">
      <Real unit="N/s" derivative="99"/>
    </ScalarVariable>
    <!-- 108 --><ScalarVariable name="der(thrust_lag[6])" valueReference="108" description="time derivative of thrust_lag[6] (0 when thrust_tau = 0)" causality="local" variability="continuous" initial="calculated">
      <Real unit="N/s" derivative="100"/>
    </ScalarVariable>
    <!-- 109 --><ScalarVariable name="der(thrust_lag[7])" valueReference="109" description="time derivative of thrust_lag[7] (0 when thrust_tau = 0)" causality="local" variability="continuous" initial="calculated">
      <Real unit="N/s" derivative="101"/>
    </ScalarVariable>
    <!-- 110 --><ScalarVariable name="der(thrust_lag[8])" valueReference="110" description="time derivative of thrust_lag[8] (0 when thrust_tau = 0)" causality="local" variability="continuous" initial="calculated">
      <Real unit="N/s" derivative="102"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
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
    </Outputs>
    <Derivatives>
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
      <Unknown index="103"/>
      <Unknown index="104"/>
      <Unknown index="105"/>
      <Unknown index="106"/>
      <Unknown index="107"/>
      <Unknown index="108"/>
      <Unknown index="109"/>
      <Unknown index="110"/>
    </Derivatives>
    <InitialUnknowns>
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
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
