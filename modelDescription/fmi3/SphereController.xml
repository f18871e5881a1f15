<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="SphereController" instantiationToken="{0d170b66-8f8e-080f-29a6-b3bf65a89b22}" description="Four-state trajectory tracking controller of a pendulum-driven spherical robot (Li &amp; Zhan 2019): shunting-model neurodynamics, magnification matrix, pseudo-inverse control law, motor speed and acceleration limiter" generationTool="sphere-fmu fmi-export" version="0.1.0" variableNamingConvention="flat">
  <CoSimulation modelIdentifier="SphereController" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" providesPerElementDependencies="false" canHandleVariableCommunicationStepSize="true" maxOutputDerivativeOrder="0" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" canReturnEarlyAfterIntermediateUpdate="false" hasEventMode="false" providesEvaluateDiscreteStates="false"/>
  <UnitDefinitions>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="rad"><BaseUnit rad="1"/></Unit>
    <Unit name="rad/s"><BaseUnit s="-1" rad="1"/></Unit>
    <Unit name="rad/s2"><BaseUnit s="-2" rad="1"/></Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <Float64Type name="m" unit="m"/>
    <Float64Type name="m/s" unit="m/s"/>
    <Float64Type name="rad" unit="rad"/>
    <Float64Type name="rad/s" unit="rad/s"/>
    <Float64Type name="rad/s2" unit="rad/s2"/>
  </TypeDefinitions>
  <LogCategories>
    <Category name="logStatusWarning" description="Warnings: questionable parameters, e.g. an unstable gain combination"/>
    <Category name="logStatusError" description="Errors: illegal call sequences, bad arguments, rejected values (always reported)"/>
    <Category name="logStatusFatal" description="Fatal errors: an internal failure; the instance must be freed (always reported)"/>
    <Category name="logStatusInfo" description="Informational messages: initialization, reset"/>
    <Category name="logAll" description="All of the above"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="300" stepSize="0.01"/>
  <ModelVariables>
    <Float64 name="time" valueReference="51" causality="independent" variability="continuous" description="Simulation time"/>
    <Float64 name="R" valueReference="0" description="Sphere radius used by the control law (&gt; 0)" causality="parameter" variability="fixed" initial="exact" start="0.3" declaredType="m"/>
    <Float64 name="A" valueReference="1" description="Shunting model: passive decay rate (&gt;= 0)" causality="parameter" variability="fixed" initial="exact" start="10" min="0"/>
    <Float64 name="B" valueReference="2" description="Shunting model: upper bound of the activity (&gt;= 0)" causality="parameter" variability="fixed" initial="exact" start="1" min="0"/>
    <Float64 name="D" valueReference="3" description="Shunting model: lower bound -D of the activity (&gt;= 0)" causality="parameter" variability="fixed" initial="exact" start="1" min="0"/>
    <Float64 name="fx" valueReference="4" description="Magnification of the x error" causality="parameter" variability="fixed" initial="exact" start="1.5"/>
    <Float64 name="fy" valueReference="5" description="Magnification of the y error" causality="parameter" variability="fixed" initial="exact" start="1.5"/>
    <Float64 name="fpsi" valueReference="6" description="Magnification of the psi error" causality="parameter" variability="fixed" initial="exact" start="1"/>
    <Float64 name="fbeta" valueReference="7" description="Magnification of the beta error (stable lateral loop needs fbeta &gt; fy)" causality="parameter" variability="fixed" initial="exact" start="5"/>
    <Float64 name="motor1_max_speed" valueReference="8" description="Drive motor speed limit (&gt;= 0)" causality="parameter" variability="fixed" initial="exact" start="3" declaredType="rad/s" min="0"/>
    <Float64 name="motor1_max_accel" valueReference="9" description="Drive motor acceleration limit (&gt;= 0)" causality="parameter" variability="fixed" initial="exact" start="5" declaredType="rad/s2" min="0"/>
    <Float64 name="motor2_max_speed" valueReference="10" description="Steer motor speed limit (&gt;= 0)" causality="parameter" variability="fixed" initial="exact" start="1" declaredType="rad/s" min="0"/>
    <Float64 name="motor2_max_accel" valueReference="11" description="Steer motor acceleration limit (&gt;= 0)" causality="parameter" variability="fixed" initial="exact" start="2" declaredType="rad/s2" min="0"/>
    <Float64 name="motor1_speed0" valueReference="12" description="Drive motor speed before the first sample" causality="parameter" variability="fixed" initial="exact" start="0" declaredType="rad/s"/>
    <Float64 name="motor2_speed0" valueReference="13" description="Steer motor speed before the first sample" causality="parameter" variability="fixed" initial="exact" start="0" declaredType="rad/s"/>
    <Float64 name="noise_sigma" valueReference="14" description="Standard deviation of the noise added to each fed-back error (&gt;= 0)" causality="parameter" variability="fixed" initial="exact" start="0" min="0"/>
    <Float64 name="line_x0" valueReference="15" description="Line reference: x at t = 0" causality="parameter" variability="fixed" initial="exact" start="0" declaredType="m"/>
    <Float64 name="line_y0" valueReference="16" description="Line reference: y at t = 0" causality="parameter" variability="fixed" initial="exact" start="0" declaredType="m"/>
    <Float64 name="line_heading" valueReference="17" description="Line reference: direction of travel" causality="parameter" variability="fixed" initial="exact" start="0" declaredType="rad"/>
    <Float64 name="line_speed" valueReference="18" description="Line reference: speed" causality="parameter" variability="fixed" initial="exact" start="0.3" declaredType="m/s"/>
    <Float64 name="circle_cx" valueReference="19" description="Circle reference: centre x" causality="parameter" variability="fixed" initial="exact" start="0" declaredType="m"/>
    <Float64 name="circle_cy" valueReference="20" description="Circle reference: centre y" causality="parameter" variability="fixed" initial="exact" start="0" declaredType="m"/>
    <Float64 name="circle_radius" valueReference="21" description="Circle reference: radius (&gt; 0)" causality="parameter" variability="fixed" initial="exact" start="2" declaredType="m"/>
    <Float64 name="circle_rate" valueReference="22" description="Circle reference: angular rate, &gt; 0 counter-clockwise" causality="parameter" variability="fixed" initial="exact" start="0.15" declaredType="rad/s"/>
    <Float64 name="circle_phase" valueReference="23" description="Circle reference: angle at t = 0" causality="parameter" variability="fixed" initial="exact" start="0" declaredType="rad"/>
    <Float64 name="x" valueReference="24" description="Measured x of the sphere&apos;s centre" causality="input" variability="continuous" start="0" declaredType="m"/>
    <Float64 name="y" valueReference="25" description="Measured y of the sphere&apos;s centre" causality="input" variability="continuous" start="0" declaredType="m"/>
    <Float64 name="psi" valueReference="26" description="Measured yaw psi" causality="input" variability="continuous" start="0" declaredType="rad"/>
    <Float64 name="beta" valueReference="27" description="Measured lean beta" causality="input" variability="continuous" start="0" declaredType="rad"/>
    <Float64 name="x_ref_in" valueReference="28" description="External reference x_d (trajectory = 0)" causality="input" variability="continuous" start="0" declaredType="m"/>
    <Float64 name="y_ref_in" valueReference="29" description="External reference y_d (trajectory = 0)" causality="input" variability="continuous" start="0" declaredType="m"/>
    <Float64 name="psi_ref_in" valueReference="30" description="External reference psi_d (trajectory = 0)" causality="input" variability="continuous" start="0" declaredType="rad"/>
    <Float64 name="beta_ref_in" valueReference="31" description="External reference beta_d (trajectory = 0)" causality="input" variability="continuous" start="0" declaredType="rad"/>
    <Float64 name="dx_ref_in" valueReference="32" description="External reference derivative dx_d/dt (trajectory = 0)" causality="input" variability="continuous" start="0" declaredType="m/s"/>
    <Float64 name="dy_ref_in" valueReference="33" description="External reference derivative dy_d/dt (trajectory = 0)" causality="input" variability="continuous" start="0" declaredType="m/s"/>
    <Float64 name="dpsi_ref_in" valueReference="34" description="External reference derivative dpsi_d/dt (trajectory = 0)" causality="input" variability="continuous" start="0" declaredType="rad/s"/>
    <Float64 name="dbeta_ref_in" valueReference="35" description="External reference derivative dbeta_d/dt (trajectory = 0)" causality="input" variability="continuous" start="0" declaredType="rad/s"/>
    <Float64 name="motor1_speed" valueReference="36" description="Drive motor speed u1 after the limiter" causality="output" variability="continuous" initial="calculated" declaredType="rad/s"/>
    <Float64 name="motor2_speed" valueReference="37" description="Steer motor speed u2 after the limiter" causality="output" variability="continuous" initial="calculated" declaredType="rad/s"/>
    <Float64 name="motor1_speed_cmd" valueReference="38" description="Commanded u1 before the limiter" causality="output" variability="continuous" initial="calculated" declaredType="rad/s"/>
    <Float64 name="motor2_speed_cmd" valueReference="39" description="Commanded u2 before the limiter" causality="output" variability="continuous" initial="calculated" declaredType="rad/s"/>
    <Float64 name="x_ref" valueReference="40" description="Reference q_d at the current sample" causality="output" variability="continuous" initial="calculated" declaredType="m"/>
    <Float64 name="y_ref" valueReference="41" description="Reference q_d at the current sample" causality="output" variability="continuous" initial="calculated" declaredType="m"/>
    <Float64 name="psi_ref" valueReference="42" description="Reference q_d at the current sample" causality="output" variability="continuous" initial="calculated" declaredType="rad"/>
    <Float64 name="beta_ref" valueReference="43" description="Reference q_d at the current sample" causality="output" variability="continuous" initial="calculated" declaredType="rad"/>
    <Float64 name="e_x" valueReference="44" description="True error x_d - x (no noise)" causality="output" variability="continuous" initial="calculated" declaredType="m"/>
    <Float64 name="e_y" valueReference="45" description="True error y_d - y (no noise)" causality="output" variability="continuous" initial="calculated" declaredType="m"/>
    <Float64 name="e_psi" valueReference="46" description="True error psi_d - psi, wrapped to (-pi, pi]" causality="output" variability="continuous" initial="calculated" declaredType="rad"/>
    <Float64 name="e_beta" valueReference="47" description="True error beta_d - beta (no noise)" causality="output" variability="continuous" initial="calculated" declaredType="rad"/>
    <Float64 name="position_error" valueReference="48" description="hypot(e_x, e_y)" causality="output" variability="continuous" initial="calculated" declaredType="m"/>
    <Int32 name="noise_seed" valueReference="49" description="Seed of the deterministic noise generator" causality="parameter" variability="fixed" initial="exact" start="1"/>
    <Int32 name="trajectory" valueReference="50" description="Reference: 0 = external (inputs *_ref_in), 1 = line, 2 = circle" causality="parameter" variability="fixed" initial="exact" start="2" min="0" max="2"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="36" dependencies="24 25 26 27 28 29 30 31 32 33 34 35"/>
    <Output valueReference="37" dependencies="24 25 26 27 28 29 30 31 32 33 34 35"/>
    <Output valueReference="38" dependencies="24 25 26 27 28 29 30 31 32 33 34 35"/>
    <Output valueReference="39" dependencies="24 25 26 27 28 29 30 31 32 33 34 35"/>
    <Output valueReference="40" dependencies="28"/>
    <Output valueReference="41" dependencies="29"/>
    <Output valueReference="42" dependencies="30"/>
    <Output valueReference="43" dependencies="31"/>
    <Output valueReference="44" dependencies="24 28"/>
    <Output valueReference="45" dependencies="25 29"/>
    <Output valueReference="46" dependencies="26 30"/>
    <Output valueReference="47" dependencies="27 31"/>
    <Output valueReference="48" dependencies="24 25 28 29"/>
    <InitialUnknown valueReference="36" dependencies="12"/>
    <InitialUnknown valueReference="37" dependencies="13"/>
    <InitialUnknown valueReference="38" dependencies="0 1 2 3 4 5 6 7 8 10 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 49 50"/>
    <InitialUnknown valueReference="39" dependencies="0 1 2 3 4 5 6 7 8 10 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 49 50"/>
    <InitialUnknown valueReference="40" dependencies="0 15 16 17 18 19 20 21 22 23 28 29 30 31 50"/>
    <InitialUnknown valueReference="41" dependencies="0 15 16 17 18 19 20 21 22 23 28 29 30 31 50"/>
    <InitialUnknown valueReference="42" dependencies="0 15 16 17 18 19 20 21 22 23 28 29 30 31 50"/>
    <InitialUnknown valueReference="43" dependencies="0 15 16 17 18 19 20 21 22 23 28 29 30 31 50"/>
    <InitialUnknown valueReference="44" dependencies="0 1 2 3 4 5 6 7 8 10 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 49 50"/>
    <InitialUnknown valueReference="45" dependencies="0 1 2 3 4 5 6 7 8 10 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 49 50"/>
    <InitialUnknown valueReference="46" dependencies="0 1 2 3 4 5 6 7 8 10 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 49 50"/>
    <InitialUnknown valueReference="47" dependencies="0 1 2 3 4 5 6 7 8 10 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 49 50"/>
    <InitialUnknown valueReference="48" dependencies="0 1 2 3 4 5 6 7 8 10 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 49 50"/>
  </ModelStructure>
</fmiModelDescription>
