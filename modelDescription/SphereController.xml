<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="SphereController" guid="{0d170b66-8f8e-080f-29a6-b3bf65a89b22}" description="Four-state trajectory tracking controller of a pendulum-driven spherical robot (Li &amp; Zhan 2019): shunting-model neurodynamics, magnification matrix, pseudo-inverse control law, motor speed and acceleration limiter" generationTool="sphere-fmu fmi-export" version="0.1.0" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="SphereController" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false"/>
  <UnitDefinitions>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="rad"><BaseUnit rad="1"/></Unit>
    <Unit name="rad/s"><BaseUnit s="-1" rad="1"/></Unit>
    <Unit name="rad/s2"><BaseUnit s="-2" rad="1"/></Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logStatusWarning" description="Warnings: questionable parameters, e.g. an unstable gain combination"/>
    <Category name="logStatusError" description="Errors: illegal call sequences, bad arguments, rejected values (always reported)"/>
    <Category name="logStatusFatal" description="Fatal errors: an internal failure; the instance must be freed (always reported)"/>
    <Category name="logStatusInfo" description="Informational messages: initialization, reset"/>
    <Category name="logAll" description="All of the above"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="300" stepSize="0.01"/>
  <ModelVariables>
    <!-- index 1 -->
    <ScalarVariable name="R" valueReference="0" description="Sphere radius used by the control law (&gt; 0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.3" unit="m"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="A" valueReference="1" description="Shunting model: passive decay rate (&gt;= 0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="10" min="0"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="B" valueReference="2" description="Shunting model: upper bound of the activity (&gt;= 0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="1" min="0"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="D" valueReference="3" description="Shunting model: lower bound -D of the activity (&gt;= 0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="1" min="0"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="fx" valueReference="4" description="Magnification of the x error" causality="parameter" variability="fixed" initial="exact">
      <Real start="1.5"/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="fy" valueReference="5" description="Magnification of the y error" causality="parameter" variability="fixed" initial="exact">
      <Real start="1.5"/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="fpsi" valueReference="6" description="Magnification of the psi error" causality="parameter" variability="fixed" initial="exact">
      <Real start="1"/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="fbeta" valueReference="7" description="Magnification of the beta error (stable lateral loop needs fbeta &gt; fy)" causality="parameter" variability="fixed" initial="exact">
      <Real start="5"/>
    </ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable name="motor1_max_speed" valueReference="8" description="Drive motor speed limit (&gt;= 0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="3" unit="rad/s" min="0"/>
    </ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable name="motor1_max_accel" valueReference="9" description="Drive motor acceleration limit (&gt;= 0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="5" unit="rad/s2" min="0"/>
    </ScalarVariable>
    <!-- index 11 -->
    <ScalarVariable name="motor2_max_speed" valueReference="10" description="Steer motor speed limit (&gt;= 0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="1" unit="rad/s" min="0"/>
    </ScalarVariable>
    <!-- index 12 -->
    <ScalarVariable name="motor2_max_accel" valueReference="11" description="Steer motor acceleration limit (&gt;= 0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="2" unit="rad/s2" min="0"/>
    </ScalarVariable>
    <!-- index 13 -->
    <ScalarVariable name="motor1_speed0" valueReference="12" description="Drive motor speed before the first sample" causality="parameter" variability="fixed" initial="exact">
      <Real start="0" unit="rad/s"/>
    </ScalarVariable>
    <!-- index 14 -->
    <ScalarVariable name="motor2_speed0" valueReference="13" description="Steer motor speed before the first sample" causality="parameter" variability="fixed" initial="exact">
      <Real start="0" unit="rad/s"/>
    </ScalarVariable>
    <!-- index 15 -->
    <ScalarVariable name="noise_sigma" valueReference="14" description="Standard deviation of the noise added to each fed-back error (&gt;= 0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0" min="0"/>
    </ScalarVariable>
    <!-- index 16 -->
    <ScalarVariable name="line_x0" valueReference="15" description="Line reference: x at t = 0" causality="parameter" variability="fixed" initial="exact">
      <Real start="0" unit="m"/>
    </ScalarVariable>
    <!-- index 17 -->
    <ScalarVariable name="line_y0" valueReference="16" description="Line reference: y at t = 0" causality="parameter" variability="fixed" initial="exact">
      <Real start="0" unit="m"/>
    </ScalarVariable>
    <!-- index 18 -->
    <ScalarVariable name="line_heading" valueReference="17" description="Line reference: direction of travel" causality="parameter" variability="fixed" initial="exact">
      <Real start="0" unit="rad"/>
    </ScalarVariable>
    <!-- index 19 -->
    <ScalarVariable name="line_speed" valueReference="18" description="Line reference: speed" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.3" unit="m/s"/>
    </ScalarVariable>
    <!-- index 20 -->
    <ScalarVariable name="circle_cx" valueReference="19" description="Circle reference: centre x" causality="parameter" variability="fixed" initial="exact">
      <Real start="0" unit="m"/>
    </ScalarVariable>
    <!-- index 21 -->
    <ScalarVariable name="circle_cy" valueReference="20" description="Circle reference: centre y" causality="parameter" variability="fixed" initial="exact">
      <Real start="0" unit="m"/>
    </ScalarVariable>
    <!-- index 22 -->
    <ScalarVariable name="circle_radius" valueReference="21" description="Circle reference: radius (&gt; 0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="2" unit="m"/>
    </ScalarVariable>
    <!-- index 23 -->
    <ScalarVariable name="circle_rate" valueReference="22" description="Circle reference: angular rate, &gt; 0 counter-clockwise" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.15" unit="rad/s"/>
    </ScalarVariable>
    <!-- index 24 -->
    <ScalarVariable name="circle_phase" valueReference="23" description="Circle reference: angle at t = 0" causality="parameter" variability="fixed" initial="exact">
      <Real start="0" unit="rad"/>
    </ScalarVariable>
    <!-- index 25 -->
    <ScalarVariable name="x" valueReference="24" description="Measured x of the sphere&apos;s centre" causality="input" variability="continuous">
      <Real start="0" unit="m"/>
    </ScalarVariable>
    <!-- index 26 -->
    <ScalarVariable name="y" valueReference="25" description="Measured y of the sphere&apos;s centre" causality="input" variability="continuous">
      <Real start="0" unit="m"/>
    </ScalarVariable>
    <!-- index 27 -->
    <ScalarVariable name="psi" valueReference="26" description="Measured yaw psi" causality="input" variability="continuous">
      <Real start="0" unit="rad"/>
    </ScalarVariable>
    <!-- index 28 -->
    <ScalarVariable name="beta" valueReference="27" description="Measured lean beta" causality="input" variability="continuous">
      <Real start="0" unit="rad"/>
    </ScalarVariable>
    <!-- index 29 -->
    <ScalarVariable name="x_ref_in" valueReference="28" description="External reference x_d (trajectory = 0)" causality="input" variability="continuous">
      <Real start="0" unit="m"/>
    </ScalarVariable>
    <!-- index 30 -->
    <ScalarVariable name="y_ref_in" valueReference="29" description="External reference y_d (trajectory = 0)" causality="input" variability="continuous">
      <Real start="0" unit="m"/>
    </ScalarVariable>
    <!-- index 31 -->
    <ScalarVariable name="psi_ref_in" valueReference="30" description="External reference psi_d (trajectory = 0)" causality="input" variability="continuous">
      <Real start="0" unit="rad"/>
    </ScalarVariable>
    <!-- index 32 -->
    <ScalarVariable name="beta_ref_in" valueReference="31" description="External reference beta_d (trajectory = 0)" causality="input" variability="continuous">
      <Real start="0" unit="rad"/>
    </ScalarVariable>
    <!-- index 33 -->
    <ScalarVariable name="dx_ref_in" valueReference="32" description="External reference derivative dx_d/dt (trajectory = 0)" causality="input" variability="continuous">
      <Real start="0" unit="m/s"/>
    </ScalarVariable>
    <!-- index 34 -->
    <ScalarVariable name="dy_ref_in" valueReference="33" description="External reference derivative dy_d/dt (trajectory = 0)" causality="input" variability="continuous">
      <Real start="0" unit="m/s"/>
    </ScalarVariable>
    <!-- index 35 -->
    <ScalarVariable name="dpsi_ref_in" valueReference="34" description="External reference derivative dpsi_d/dt (trajectory = 0)" causality="input" variability="continuous">
      <Real start="0" unit="rad/s"/>
    </ScalarVariable>
    <!-- index 36 -->
    <ScalarVariable name="dbeta_ref_in" valueReference="35" description="External reference derivative dbeta_d/dt (trajectory = 0)" causality="input" variability="continuous">
      <Real start="0" unit="rad/s"/>
    </ScalarVariable>
    <!-- index 37 -->
    <ScalarVariable name="motor1_speed" valueReference="36" description="Drive motor speed u1 after the limiter" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 38 -->
    <ScalarVariable name="motor2_speed" valueReference="37" description="Steer motor speed u2 after the limiter" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 39 -->
    <ScalarVariable name="motor1_speed_cmd" valueReference="38" description="Commanded u1 before the limiter" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 40 -->
    <ScalarVariable name="motor2_speed_cmd" valueReference="39" description="Commanded u2 before the limiter" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 41 -->
    <ScalarVariable name="x_ref" valueReference="40" description="Reference q_d at the current sample" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 42 -->
    <ScalarVariable name="y_ref" valueReference="41" description="Reference q_d at the current sample" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 43 -->
    <ScalarVariable name="psi_ref" valueReference="42" description="Reference q_d at the current sample" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 44 -->
    <ScalarVariable name="beta_ref" valueReference="43" description="Reference q_d at the current sample" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 45 -->
    <ScalarVariable name="e_x" valueReference="44" description="True error x_d - x (no noise)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 46 -->
    <ScalarVariable name="e_y" valueReference="45" description="True error y_d - y (no noise)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 47 -->
    <ScalarVariable name="e_psi" valueReference="46" description="True error psi_d - psi, wrapped to (-pi, pi]" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 48 -->
    <ScalarVariable name="e_beta" valueReference="47" description="True error beta_d - beta (no noise)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 49 -->
    <ScalarVariable name="position_error" valueReference="48" description="hypot(e_x, e_y)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 50 -->
    <ScalarVariable name="noise_seed" valueReference="0" description="Seed of the deterministic noise generator" causality="parameter" variability="fixed" initial="exact">
      <Integer start="1"/>
    </ScalarVariable>
    <!-- index 51 -->
    <ScalarVariable name="trajectory" valueReference="1" description="Reference: 0 = external (inputs *_ref_in), 1 = line, 2 = circle" causality="parameter" variability="fixed" initial="exact">
      <Integer start="2" min="0" max="2"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="37" dependencies="25 26 27 28 29 30 31 32 33 34 35 36"/>
      <Unknown index="38" dependencies="25 26 27 28 29 30 31 32 33 34 35 36"/>
      <Unknown index="39" dependencies="25 26 27 28 29 30 31 32 33 34 35 36"/>
      <Unknown index="40" dependencies="25 26 27 28 29 30 31 32 33 34 35 36"/>
      <Unknown index="41" dependencies="29"/>
      <Unknown index="42" dependencies="30"/>
      <Unknown index="43" dependencies="31"/>
      <Unknown index="44" dependencies="32"/>
      <Unknown index="45" dependencies="25 29"/>
      <Unknown index="46" dependencies="26 30"/>
      <Unknown index="47" dependencies="27 31"/>
      <Unknown index="48" dependencies="28 32"/>
      <Unknown index="49" dependencies="25 26 29 30"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="37" dependencies="13"/>
      <Unknown index="38" dependencies="14"/>
      <Unknown index="39" dependencies="1 2 3 4 5 6 7 8 9 11 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 50 51"/>
      <Unknown index="40" dependencies="1 2 3 4 5 6 7 8 9 11 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 50 51"/>
      <Unknown index="41" dependencies="1 16 17 18 19 20 21 22 23 24 29 30 31 32 51"/>
      <Unknown index="42" dependencies="1 16 17 18 19 20 21 22 23 24 29 30 31 32 51"/>
      <Unknown index="43" dependencies="1 16 17 18 19 20 21 22 23 24 29 30 31 32 51"/>
      <Unknown index="44" dependencies="1 16 17 18 19 20 21 22 23 24 29 30 31 32 51"/>
      <Unknown index="45" dependencies="1 2 3 4 5 6 7 8 9 11 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 50 51"/>
      <Unknown index="46" dependencies="1 2 3 4 5 6 7 8 9 11 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 50 51"/>
      <Unknown index="47" dependencies="1 2 3 4 5 6 7 8 9 11 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 50 51"/>
      <Unknown index="48" dependencies="1 2 3 4 5 6 7 8 9 11 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 50 51"/>
      <Unknown index="49" dependencies="1 2 3 4 5 6 7 8 9 11 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 50 51"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
