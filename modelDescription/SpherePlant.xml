<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="SpherePlant" guid="{9a78fb31-1c72-1882-562e-aa966951d1ec}" description="Rolling kinematics of a spherical mobile robot driven by a 2-DOF pendulum (Li &amp; Zhan 2019)" generationTool="sphere-fmu fmi-export" version="0.1.0" variableNamingConvention="flat" numberOfEventIndicators="2">
  <ModelExchange modelIdentifier="SpherePlant" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="true" completedIntegratorStepNotNeeded="true"/>
  <CoSimulation modelIdentifier="SpherePlant" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="true" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false"/>
  <UnitDefinitions>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="rad"><BaseUnit rad="1"/></Unit>
    <Unit name="rad/s"><BaseUnit s="-1" rad="1"/></Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logStatusWarning" description="Warnings: questionable parameters, e.g. an unstable gain combination"/>
    <Category name="logStatusError" description="Errors: illegal call sequences, bad arguments, rejected values (always reported)"/>
    <Category name="logStatusFatal" description="Fatal errors: an internal failure; the instance must be freed (always reported)"/>
    <Category name="logStatusInfo" description="Informational messages: initialization, reset"/>
    <Category name="logAll" description="All of the above"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="60" stepSize="0.01"/>
  <ModelVariables>
    <!-- index 1 -->
    <ScalarVariable name="R" valueReference="0" description="Radius of the spherical shell (&gt; 0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.3" unit="m"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="beta_max" valueReference="1" description="Mechanical stop of the lean angle, 0 &lt; beta_max &lt; pi/2" causality="parameter" variability="fixed" initial="exact">
      <Real start="1.2" unit="rad"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="x0" valueReference="2" description="Initial x of the sphere&apos;s centre" causality="parameter" variability="fixed" initial="exact">
      <Real start="0" unit="m"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="y0" valueReference="3" description="Initial y of the sphere&apos;s centre" causality="parameter" variability="fixed" initial="exact">
      <Real start="0" unit="m"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="psi0" valueReference="4" description="Initial yaw (heading) psi" causality="parameter" variability="fixed" initial="exact">
      <Real start="0" unit="rad"/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="beta0" valueReference="5" description="Initial lean beta, |beta0| &lt;= beta_max" causality="parameter" variability="fixed" initial="exact">
      <Real start="0" unit="rad"/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="phi0" valueReference="6" description="Initial roll phi" causality="parameter" variability="fixed" initial="exact">
      <Real start="0" unit="rad"/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="motor1_speed" valueReference="7" description="u1 = phi_dot: drive motor speed (rolls the shell)" causality="input" variability="continuous">
      <Real start="0" unit="rad/s"/>
    </ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable name="motor2_speed" valueReference="8" description="u2 = beta_dot: steer motor speed (leans the shell)" causality="input" variability="continuous">
      <Real start="0" unit="rad/s"/>
    </ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable name="slip_vx" valueReference="9" description="Ground drift added to x_dot" causality="input" variability="continuous">
      <Real start="0" unit="m/s"/>
    </ScalarVariable>
    <!-- index 11 -->
    <ScalarVariable name="slip_vy" valueReference="10" description="Ground drift added to y_dot" causality="input" variability="continuous">
      <Real start="0" unit="m/s"/>
    </ScalarVariable>
    <!-- index 12 -->
    <ScalarVariable name="x" valueReference="11" description="x of the sphere&apos;s centre" causality="output" variability="continuous" initial="calculated">
      <Real unit="m" nominal="1"/>
    </ScalarVariable>
    <!-- index 13 -->
    <ScalarVariable name="y" valueReference="12" description="y of the sphere&apos;s centre" causality="output" variability="continuous" initial="calculated">
      <Real unit="m" nominal="1"/>
    </ScalarVariable>
    <!-- index 14 -->
    <ScalarVariable name="psi" valueReference="13" description="Yaw psi (not wrapped)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad" nominal="1"/>
    </ScalarVariable>
    <!-- index 15 -->
    <ScalarVariable name="beta" valueReference="14" description="Lean beta" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad" nominal="1"/>
    </ScalarVariable>
    <!-- index 16 -->
    <ScalarVariable name="phi" valueReference="15" description="Roll phi" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad" nominal="1"/>
    </ScalarVariable>
    <!-- index 17 -->
    <ScalarVariable name="der(x)" valueReference="16" description="x_dot" causality="local" variability="continuous" initial="calculated">
      <Real unit="m/s" derivative="12"/>
    </ScalarVariable>
    <!-- index 18 -->
    <ScalarVariable name="der(y)" valueReference="17" description="y_dot" causality="local" variability="continuous" initial="calculated">
      <Real unit="m/s" derivative="13"/>
    </ScalarVariable>
    <!-- index 19 -->
    <ScalarVariable name="der(psi)" valueReference="18" description="psi_dot" causality="local" variability="continuous" initial="calculated">
      <Real unit="rad/s" derivative="14"/>
    </ScalarVariable>
    <!-- index 20 -->
    <ScalarVariable name="der(beta)" valueReference="19" description="beta_dot: motor2_speed, or 0 while the lean is held at a stop" causality="local" variability="continuous" initial="calculated">
      <Real unit="rad/s" derivative="15"/>
    </ScalarVariable>
    <!-- index 21 -->
    <ScalarVariable name="der(phi)" valueReference="20" description="phi_dot" causality="local" variability="continuous" initial="calculated">
      <Real unit="rad/s" derivative="16"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="12" dependencies=""/>
      <Unknown index="13" dependencies=""/>
      <Unknown index="14" dependencies=""/>
      <Unknown index="15" dependencies=""/>
      <Unknown index="16" dependencies=""/>
    </Outputs>
    <Derivatives>
      <Unknown index="17" dependencies="8 9 10 14 15"/>
      <Unknown index="18" dependencies="8 9 11 14 15"/>
      <Unknown index="19" dependencies="8 15"/>
      <Unknown index="20" dependencies="9"/>
      <Unknown index="21" dependencies="8"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="12" dependencies="3"/>
      <Unknown index="13" dependencies="4"/>
      <Unknown index="14" dependencies="5"/>
      <Unknown index="15" dependencies="6"/>
      <Unknown index="16" dependencies="7"/>
      <Unknown index="17" dependencies="5 6 8 9 10"/>
      <Unknown index="18" dependencies="5 6 8 9 11"/>
      <Unknown index="19" dependencies="6 8"/>
      <Unknown index="20" dependencies="9"/>
      <Unknown index="21" dependencies="8"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
