<?xml version="1.0" encoding="UTF-8"?>
<!-- Hand-kept: value references and defaults must agree with config.h and co_sim/fmu_variables.py (tests/test_fmu_build.py checks). -->
<fmiModelDescription fmiVersion="3.0" modelName="odin" instantiationToken="{04b272b9-28bb-4aae-b2b9-f133cdaeffb3}" description="ODIN AUV plant (Podder and Sarkar 2001) with eight thrusters: saturation, lag, partial loss, fault modes and motor currents" version="0.1.0" generationTool="odin-ftc-cosim (hand-written)" variableNamingConvention="structured">
  <ModelExchange modelIdentifier="odin" needsCompletedIntegratorStep="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" providesPerElementDependencies="false" providesEvaluateDiscreteStates="false"/>
  <CoSimulation modelIdentifier="odin" canHandleVariableCommunicationStepSize="true" maxOutputDerivativeOrder="0" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" providesPerElementDependencies="false" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" canReturnEarlyAfterIntermediateUpdate="false" hasEventMode="false" providesEvaluateDiscreteStates="false"/>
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
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous" description="simulation time" unit="s"/>
    <Float64 name="thrust_cmd[1]" valueReference="1" description="commanded force of thruster 1" causality="input" variability="continuous" unit="N" start="0.0"/>
    <Float64 name="thrust_cmd[2]" valueReference="2" description="commanded force of thruster 2" causality="input" variability="continuous" unit="N" start="0.0"/>
    <Float64 name="thrust_cmd[3]" valueReference="3" description="commanded force of thruster 3" causality="input" variability="continuous" unit="N" start="0.0"/>
    <Float64 name="thrust_cmd[4]" valueReference="4" description="commanded force of thruster 4" causality="input" variability="continuous" unit="N" start="0.0"/>
    <Float64 name="thrust_cmd[5]" valueReference="5" description="commanded force of thruster 5" causality="input" variability="continuous" unit="N" start="0.0"/>
    <Float64 name="thrust_cmd[6]" valueReference="6" description="commanded force of thruster 6" causality="input" variability="continuous" unit="N" start="0.0"/>
    <Float64 name="thrust_cmd[7]" valueReference="7" description="commanded force of thruster 7" causality="input" variability="continuous" unit="N" start="0.0"/>
    <Float64 name="thrust_cmd[8]" valueReference="8" description="commanded force of thruster 8" causality="input" variability="continuous" unit="N" start="0.0"/>
    <Float64 name="efficiency[1]" valueReference="9" description="delivered fraction of thruster 1 (partial loss)" causality="input" variability="continuous" min="0.0" max="1.0" start="1.0"/>
    <Float64 name="efficiency[2]" valueReference="10" description="delivered fraction of thruster 2 (partial loss)" causality="input" variability="continuous" min="0.0" max="1.0" start="1.0"/>
    <Float64 name="efficiency[3]" valueReference="11" description="delivered fraction of thruster 3 (partial loss)" causality="input" variability="continuous" min="0.0" max="1.0" start="1.0"/>
    <Float64 name="efficiency[4]" valueReference="12" description="delivered fraction of thruster 4 (partial loss)" causality="input" variability="continuous" min="0.0" max="1.0" start="1.0"/>
    <Float64 name="efficiency[5]" valueReference="13" description="delivered fraction of thruster 5 (partial loss)" causality="input" variability="continuous" min="0.0" max="1.0" start="1.0"/>
    <Float64 name="efficiency[6]" valueReference="14" description="delivered fraction of thruster 6 (partial loss)" causality="input" variability="continuous" min="0.0" max="1.0" start="1.0"/>
    <Float64 name="efficiency[7]" valueReference="15" description="delivered fraction of thruster 7 (partial loss)" causality="input" variability="continuous" min="0.0" max="1.0" start="1.0"/>
    <Float64 name="efficiency[8]" valueReference="16" description="delivered fraction of thruster 8 (partial loss)" causality="input" variability="continuous" min="0.0" max="1.0" start="1.0"/>
    <Int32 name="fault[1]" valueReference="17" description="fault mode of thruster 1: 0 healthy, 1 lost propeller, 2 jammed" causality="input" variability="discrete" min="0" max="2" start="0"/>
    <Int32 name="fault[2]" valueReference="18" description="fault mode of thruster 2: 0 healthy, 1 lost propeller, 2 jammed" causality="input" variability="discrete" min="0" max="2" start="0"/>
    <Int32 name="fault[3]" valueReference="19" description="fault mode of thruster 3: 0 healthy, 1 lost propeller, 2 jammed" causality="input" variability="discrete" min="0" max="2" start="0"/>
    <Int32 name="fault[4]" valueReference="20" description="fault mode of thruster 4: 0 healthy, 1 lost propeller, 2 jammed" causality="input" variability="discrete" min="0" max="2" start="0"/>
    <Int32 name="fault[5]" valueReference="21" description="fault mode of thruster 5: 0 healthy, 1 lost propeller, 2 jammed" causality="input" variability="discrete" min="0" max="2" start="0"/>
    <Int32 name="fault[6]" valueReference="22" description="fault mode of thruster 6: 0 healthy, 1 lost propeller, 2 jammed" causality="input" variability="discrete" min="0" max="2" start="0"/>
    <Int32 name="fault[7]" valueReference="23" description="fault mode of thruster 7: 0 healthy, 1 lost propeller, 2 jammed" causality="input" variability="discrete" min="0" max="2" start="0"/>
    <Int32 name="fault[8]" valueReference="24" description="fault mode of thruster 8: 0 healthy, 1 lost propeller, 2 jammed" causality="input" variability="discrete" min="0" max="2" start="0"/>
    <Float64 name="eta[1]" valueReference="25" description="pose, NED frame: x (north)" causality="output" variability="continuous" initial="calculated" unit="m"/>
    <Float64 name="eta[2]" valueReference="26" description="pose, NED frame: y (east)" causality="output" variability="continuous" initial="calculated" unit="m"/>
    <Float64 name="eta[3]" valueReference="27" description="pose, NED frame: z (down)" causality="output" variability="continuous" initial="calculated" unit="m"/>
    <Float64 name="eta[4]" valueReference="28" description="pose, NED frame: phi (roll)" causality="output" variability="continuous" initial="calculated" unit="rad"/>
    <Float64 name="eta[5]" valueReference="29" description="pose, NED frame: theta (pitch)" causality="output" variability="continuous" initial="calculated" unit="rad"/>
    <Float64 name="eta[6]" valueReference="30" description="pose, NED frame: psi (yaw)" causality="output" variability="continuous" initial="calculated" unit="rad"/>
    <Float64 name="nu[1]" valueReference="31" description="body-frame velocity: u (surge)" causality="output" variability="continuous" initial="calculated" unit="m/s"/>
    <Float64 name="nu[2]" valueReference="32" description="body-frame velocity: v (sway)" causality="output" variability="continuous" initial="calculated" unit="m/s"/>
    <Float64 name="nu[3]" valueReference="33" description="body-frame velocity: w (heave)" causality="output" variability="continuous" initial="calculated" unit="m/s"/>
    <Float64 name="nu[4]" valueReference="34" description="body-frame velocity: p (roll rate)" causality="output" variability="continuous" initial="calculated" unit="rad/s"/>
    <Float64 name="nu[5]" valueReference="35" description="body-frame velocity: q (pitch rate)" causality="output" variability="continuous" initial="calculated" unit="rad/s"/>
    <Float64 name="nu[6]" valueReference="36" description="body-frame velocity: r (yaw rate)" causality="output" variability="continuous" initial="calculated" unit="rad/s"/>
    <Float64 name="thrust[1]" valueReference="37" description="force delivered by thruster 1" causality="output" variability="continuous" initial="calculated" unit="N"/>
    <Float64 name="thrust[2]" valueReference="38" description="force delivered by thruster 2" causality="output" variability="continuous" initial="calculated" unit="N"/>
    <Float64 name="thrust[3]" valueReference="39" description="force delivered by thruster 3" causality="output" variability="continuous" initial="calculated" unit="N"/>
    <Float64 name="thrust[4]" valueReference="40" description="force delivered by thruster 4" causality="output" variability="continuous" initial="calculated" unit="N"/>
    <Float64 name="thrust[5]" valueReference="41" description="force delivered by thruster 5" causality="output" variability="continuous" initial="calculated" unit="N"/>
    <Float64 name="thrust[6]" valueReference="42" description="force delivered by thruster 6" causality="output" variability="continuous" initial="calculated" unit="N"/>
    <Float64 name="thrust[7]" valueReference="43" description="force delivered by thruster 7" causality="output" variability="continuous" initial="calculated" unit="N"/>
    <Float64 name="thrust[8]" valueReference="44" description="force delivered by thruster 8" causality="output" variability="continuous" initial="calculated" unit="N"/>
    <Float64 name="current[1]" valueReference="45" description="motor current of thruster 1" causality="output" variability="continuous" initial="calculated" unit="A"/>
    <Float64 name="current[2]" valueReference="46" description="motor current of thruster 2" causality="output" variability="continuous" initial="calculated" unit="A"/>
    <Float64 name="current[3]" valueReference="47" description="motor current of thruster 3" causality="output" variability="continuous" initial="calculated" unit="A"/>
    <Float64 name="current[4]" valueReference="48" description="motor current of thruster 4" causality="output" variability="continuous" initial="calculated" unit="A"/>
    <Float64 name="current[5]" valueReference="49" description="motor current of thruster 5" causality="output" variability="continuous" initial="calculated" unit="A"/>
    <Float64 name="current[6]" valueReference="50" description="motor current of thruster 6" causality="output" variability="continuous" initial="calculated" unit="A"/>
    <Float64 name="current[7]" valueReference="51" description="motor current of thruster 7" causality="output" variability="continuous" initial="calculated" unit="A"/>
    <Float64 name="current[8]" valueReference="52" description="motor current of thruster 8" causality="output" variability="continuous" initial="calculated" unit="A"/>
    <Float64 name="eta0[1]" valueReference="53" description="initial pose: x (north)" causality="parameter" variability="fixed" initial="exact" unit="m" start="0.0"/>
    <Float64 name="eta0[2]" valueReference="54" description="initial pose: y (east)" causality="parameter" variability="fixed" initial="exact" unit="m" start="0.0"/>
    <Float64 name="eta0[3]" valueReference="55" description="initial pose: z (down)" causality="parameter" variability="fixed" initial="exact" unit="m" start="0.0"/>
    <Float64 name="eta0[4]" valueReference="56" description="initial pose: phi (roll)" causality="parameter" variability="fixed" initial="exact" unit="rad" start="0.0"/>
    <Float64 name="eta0[5]" valueReference="57" description="initial pose: theta (pitch)" causality="parameter" variability="fixed" initial="exact" unit="rad" start="0.0"/>
    <Float64 name="eta0[6]" valueReference="58" description="initial pose: psi (yaw)" causality="parameter" variability="fixed" initial="exact" unit="rad" start="0.0"/>
    <Float64 name="nu0[1]" valueReference="59" description="initial body velocity: u (surge)" causality="parameter" variability="fixed" initial="exact" unit="m/s" start="0.0"/>
    <Float64 name="nu0[2]" valueReference="60" description="initial body velocity: v (sway)" causality="parameter" variability="fixed" initial="exact" unit="m/s" start="0.0"/>
    <Float64 name="nu0[3]" valueReference="61" description="initial body velocity: w (heave)" causality="parameter" variability="fixed" initial="exact" unit="m/s" start="0.0"/>
    <Float64 name="nu0[4]" valueReference="62" description="initial body velocity: p (roll rate)" causality="parameter" variability="fixed" initial="exact" unit="rad/s" start="0.0"/>
    <Float64 name="nu0[5]" valueReference="63" description="initial body velocity: q (pitch rate)" causality="parameter" variability="fixed" initial="exact" unit="rad/s" start="0.0"/>
    <Float64 name="nu0[6]" valueReference="64" description="initial body velocity: r (yaw rate)" causality="parameter" variability="fixed" initial="exact" unit="rad/s" start="0.0"/>
    <Float64 name="r" valueReference="65" description="hull radius" causality="parameter" variability="fixed" initial="exact" unit="m" start="0.31"/>
    <Float64 name="m" valueReference="66" description="mass" causality="parameter" variability="fixed" initial="exact" unit="kg" start="125.0"/>
    <Float64 name="zG" valueReference="67" description="centre of gravity below the geometric centre (body z)" causality="parameter" variability="fixed" initial="exact" unit="m" start="0.05"/>
    <Float64 name="rho" valueReference="68" description="water density" causality="parameter" variability="fixed" initial="exact" unit="kg/m3" start="1000.0"/>
    <Float64 name="rho_v" valueReference="69" description="mean density of the vehicle" causality="parameter" variability="fixed" initial="exact" unit="kg/m3" start="965.0"/>
    <Float64 name="g" valueReference="70" description="gravity" causality="parameter" variability="fixed" initial="exact" unit="m/s2" start="9.81"/>
    <Float64 name="dt1" valueReference="71" description="translational quadratic damping" causality="parameter" variability="fixed" initial="exact" unit="N.s2/m2" min="0.0" start="148.0"/>
    <Float64 name="dt2" valueReference="72" description="translational linear damping" causality="parameter" variability="fixed" initial="exact" unit="N.s/m" min="0.0" start="100.0"/>
    <Float64 name="d1" valueReference="73" description="angular quadratic damping" causality="parameter" variability="fixed" initial="exact" unit="N.m.s2" min="0.0" start="280.0"/>
    <Float64 name="d2" valueReference="74" description="angular linear damping" causality="parameter" variability="fixed" initial="exact" unit="N.m.s" min="0.0" start="230.0"/>
    <Float64 name="R" valueReference="75" description="lever arm of the vertical thrusters" causality="parameter" variability="fixed" initial="exact" unit="m" start="0.381"/>
    <Float64 name="Rz" valueReference="76" description="lever arm of the horizontal thrusters" causality="parameter" variability="fixed" initial="exact" unit="m" start="0.508"/>
    <Float64 name="thrust_max" valueReference="77" description="saturation of each thruster" causality="parameter" variability="fixed" initial="exact" unit="N" start="40.0"/>
    <Float64 name="thrust_tau" valueReference="78" description="first-order thruster lag time constant (0: ideal thruster)" causality="parameter" variability="fixed" initial="exact" unit="s" min="0.0" start="0.0"/>
    <Float64 name="I_idle" valueReference="79" description="motor idle current" causality="parameter" variability="fixed" initial="exact" unit="A" min="0.0" start="0.2"/>
    <Float64 name="k_I" valueReference="80" description="motor current per newton of effort" causality="parameter" variability="fixed" initial="exact" unit="A/N" min="0.0" start="0.1"/>
    <Float64 name="I_stall" valueReference="81" description="motor current of a jammed thruster" causality="parameter" variability="fixed" initial="exact" unit="A" min="0.0" start="8.0"/>
    <Float64 name="internal_step" valueReference="82" description="Co-Simulation: step of the internal fixed-step RK4 solver" causality="parameter" variability="fixed" initial="exact" unit="s" start="0.001"/>
    <Float64 name="der(eta[1])" valueReference="83" description="time derivative of eta[1]" causality="local" variability="continuous" initial="calculated" unit="m/s" derivative="25"/>
    <Float64 name="der(eta[2])" valueReference="84" description="time derivative of eta[2]" causality="local" variability="continuous" initial="calculated" unit="m/s" derivative="26"/>
    <Float64 name="der(eta[3])" valueReference="85" description="time derivative of eta[3]" causality="local" variability="continuous" initial="calculated" unit="m/s" derivative="27"/>
    <Float64 name="der(eta[4])" valueReference="86" description="time derivative of eta[4]" causality="local" variability="continuous" initial="calculated" unit="rad/s" derivative="28"/>
    <Float64 name="der(eta[5])" valueReference="87" description="time derivative of eta[5]" causality="local" variability="continuous" initial="calculated" unit="rad/s" derivative="29"/>
    <Float64 name="der(eta[6])" valueReference="88" description="time derivative of eta[6]" causality="local" variability="continuous" initial="calculated" unit="rad/s" derivative="30"/>
    <Float64 name="der(nu[1])" valueReference="89" description="time derivative of nu[1]" causality="local" variability="continuous" initial="calculated" unit="m/s2" derivative="31"/>
    <Float64 name="der(nu[2])" valueReference="90" description="time derivative of nu[2]" causality="local" variability="continuous" initial="calculated" unit="m/s2" derivative="32"/>
    <Float64 name="der(nu[3])" valueReference="91" description="time derivative of nu[3]" causality="local" variability="continuous" initial="calculated" unit="m/s2" derivative="33"/>
    <Float64 name="der(nu[4])" valueReference="92" description="time derivative of nu[4]" causality="local" variability="continuous" initial="calculated" unit="rad/s2" derivative="34"/>
    <Float64 name="der(nu[5])" valueReference="93" description="time derivative of nu[5]" causality="local" variability="continuous" initial="calculated" unit="rad/s2" derivative="35"/>
    <Float64 name="der(nu[6])" valueReference="94" description="time derivative of nu[6]" causality="local" variability="continuous" initial="calculated" unit="rad/s2" derivative="36"/>
    <Float64 name="thrust_lag[1]" valueReference="95" description="effort of thruster 1 behind its first-order lag; a constant, unused state when thrust_tau = 0" causality="local" variability="continuous" initial="calculated" unit="N"/>
    <Float64 name="thrust_lag[2]" valueReference="96" description="effort of thruster 2 behind its first-order lag; a constant, unused state when thrust_tau = 0" causality="local" variability="continuous" initial="calculated" unit="N"/>
    <Float64 name="thrust_lag[3]" valueReference="97" description="effort of thruster 3 behind its first-order lag; a constant, unused state when thrust_tau = 0" causality="local" variability="continuous" initial="calculated" unit="N"/>
    <Float64 name="thrust_lag[4]" valueReference="98" description="effort of thruster 4 behind its first-order lag; a constant, unused state when thrust_tau = 0" causality="local" variability="continuous" initial="calculated" unit="N"/>
    <Float64 name="thrust_lag[5]" valueReference="99" description="effort of thruster 5 behind its first-order lag; a constant, unused state when thrust_tau = 0" causality="local" variability="continuous" initial="calculated" unit="N"/>
    <Float64 name="thrust_lag[6]" valueReference="100" description="effort of thruster 6 behind its first-order lag; a constant, unused state when thrust_tau = 0" causality="local" variability="continuous" initial="calculated" unit="N"/>
    <Float64 name="thrust_lag[7]" valueReference="101" description="effort of thruster 7 behind its first-order lag; a constant, unused state when thrust_tau = 0" causality="local" variability="continuous" initial="calculated" unit="N"/>
    <Float64 name="thrust_lag[8]" valueReference="102" description="effort of thruster 8 behind its first-order lag; a constant, unused state when thrust_tau = 0" causality="local" variability="continuous" initial="calculated" unit="N"/>
    <Float64 name="der(thrust_lag[1])" valueReference="103" description="time derivative of thrust_lag[1] (0 when thrust_tau = 0)" causality="local" variability="continuous" initial="calculated" unit="N/s" derivative="95"/>
    <Float64 name="der(thrust_lag[2])" valueReference="104" description="time derivative of thrust_lag[2] (0 when thrust_tau = 0)" causality="local" variability="continuous" initial="calculated" unit="N/s" derivative="96"/>
    <Float64 name="der(thrust_lag[3])" valueReference="105" description="time derivative of thrust_lag[3] (0 when thrust_tau = 0)" causality="local" variability="continuous" initial="calculated" unit="N/s" derivative="97"/>
    <Float64 name="der(thrust_lag[4])" valueReference="106" description="time derivative of thrust_lag[4] (0 when thrust_tau = 0)" causality="local" variability="continuous" initial="calculated" unit="N/s" derivative="98"/>
    <Float64 name="der(thrust_lag[5])" valueReference="107" description="time derivative of thrust_lag[5] (0 when thrust_tau = 0)" causality="local" variability="continuous" initial="calculated" unit="N/s" derivative="99"/>
    <Float64 name="der(thrust_lag[6])" valueReference="108" description="time derivative of thrust_lag[6] (0 when thrust_tau = 0)" causality="local" variability="continuous" initial="calculated" unit="N/s" derivative="100"/>
    <Float64 name="der(thrust_lag[7])" valueReference="109" description="time derivative of thrust_lag[7] (0 when thrust_tau = 0)" causality="local" variability="continuous" initial="calculated" unit="N/s" derivative="101"/>
    <Float64 name="der(thrust_lag[8])" valueReference="110" description="time derivative of thrust_lag[8] (0 when thrust_tau = 0)" causality="local" variability="continuous" initial="calculated" unit="N/s" derivative="102"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="25"/>
    <Output valueReference="26"/>
    <Output valueReference="27"/>
    <Output valueReference="28"/>
    <Output valueReference="29"/>
    <Output valueReference="30"/>
    <Output valueReference="31"/>
    <Output valueReference="32"/>
    <Output valueReference="33"/>
    <Output valueReference="34"/>
    <Output valueReference="35"/>
    <Output valueReference="36"/>
    <Output valueReference="37"/>
    <Output valueReference="38"/>
    <Output valueReference="39"/>
    <Output valueReference="40"/>
    <Output valueReference="41"/>
    <Output valueReference="42"/>
    <Output valueReference="43"/>
    <Output valueReference="44"/>
    <Output valueReference="45"/>
    <Output valueReference="46"/>
    <Output valueReference="47"/>
    <Output valueReference="48"/>
    <Output valueReference="49"/>
    <Output valueReference="50"/>
    <Output valueReference="51"/>
    <Output valueReference="52"/>
    <ContinuousStateDerivative valueReference="83"/>
    <ContinuousStateDerivative valueReference="84"/>
    <ContinuousStateDerivative valueReference="85"/>
    <ContinuousStateDerivative valueReference="86"/>
    <ContinuousStateDerivative valueReference="87"/>
    <ContinuousStateDerivative valueReference="88"/>
    <ContinuousStateDerivative valueReference="89"/>
    <ContinuousStateDerivative valueReference="90"/>
    <ContinuousStateDerivative valueReference="91"/>
    <ContinuousStateDerivative valueReference="92"/>
    <ContinuousStateDerivative valueReference="93"/>
    <ContinuousStateDerivative valueReference="94"/>
    <ContinuousStateDerivative valueReference="103"/>
    <ContinuousStateDerivative valueReference="104"/>
    <ContinuousStateDerivative valueReference="105"/>
    <ContinuousStateDerivative valueReference="106"/>
    <ContinuousStateDerivative valueReference="107"/>
    <ContinuousStateDerivative valueReference="108"/>
    <ContinuousStateDerivative valueReference="109"/>
    <ContinuousStateDerivative valueReference="110"/>
    <InitialUnknown valueReference="25"/>
    <InitialUnknown valueReference="26"/>
    <InitialUnknown valueReference="27"/>
    <InitialUnknown valueReference="28"/>
    <InitialUnknown valueReference="29"/>
    <InitialUnknown valueReference="30"/>
    <InitialUnknown valueReference="31"/>
    <InitialUnknown valueReference="32"/>
    <InitialUnknown valueReference="33"/>
    <InitialUnknown valueReference="34"/>
    <InitialUnknown valueReference="35"/>
    <InitialUnknown valueReference="36"/>
    <InitialUnknown valueReference="37"/>
    <InitialUnknown valueReference="38"/>
    <InitialUnknown valueReference="39"/>
    <InitialUnknown valueReference="40"/>
    <InitialUnknown valueReference="41"/>
    <InitialUnknown valueReference="42"/>
    <InitialUnknown valueReference="43"/>
    <InitialUnknown valueReference="44"/>
    <InitialUnknown valueReference="45"/>
    <InitialUnknown valueReference="46"/>
    <InitialUnknown valueReference="47"/>
    <InitialUnknown valueReference="48"/>
    <InitialUnknown valueReference="49"/>
    <InitialUnknown valueReference="50"/>
    <InitialUnknown valueReference="51"/>
    <InitialUnknown valueReference="52"/>
    <InitialUnknown valueReference="83"/>
    <InitialUnknown valueReference="84"/>
    <InitialUnknown valueReference="85"/>
    <InitialUnknown valueReference="86"/>
    <InitialUnknown valueReference="87"/>
    <InitialUnknown valueReference="88"/>
    <InitialUnknown valueReference="89"/>
    <InitialUnknown valueReference="90"/>
    <InitialUnknown valueReference="91"/>
    <InitialUnknown valueReference="92"/>
    <InitialUnknown valueReference="93"/>
    <InitialUnknown valueReference="94"/>
    <InitialUnknown valueReference="95"/>
    <InitialUnknown valueReference="96"/>
    <InitialUnknown valueReference="97"/>
    <InitialUnknown valueReference="98"/>
    <InitialUnknown valueReference="99"/>
    <InitialUnknown valueReference="100"/>
    <InitialUnknown valueReference="101"/>
    <InitialUnknown valueReference="102"/>
    <InitialUnknown valueReference="103"/>
    <InitialUnknown valueReference="104"/>
    <InitialUnknown valueReference="105"/>
    <InitialUnknown valueReference="106"/>
    <InitialUnknown valueReference="107"/>
    <InitialUnknown valueReference="108"/>
    <InitialUnknown valueReference="109"/>
    <InitialUnknown valueReference="110"/>
  </ModelStructure>
</fmiModelDescription>
