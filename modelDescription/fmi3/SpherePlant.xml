<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="SpherePlant" instantiationToken="{9a78fb31-1c72-1882-562e-aa966951d1ec}" description="Rolling kinematics of a spherical mobile robot driven by a 2-DOF pendulum (Li &amp; Zhan 2019)" generationTool="sphere-fmu fmi-export" version="0.1.0" variableNamingConvention="flat">
  <ModelExchange modelIdentifier="SpherePlant" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="true" providesAdjointDerivatives="true" providesPerElementDependencies="false" needsCompletedIntegratorStep="false" providesEvaluateDiscreteStates="false"/>
  <CoSimulation modelIdentifier="SpherePlant" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="true" providesAdjointDerivatives="true" providesPerElementDependencies="false" canHandleVariableCommunicationStepSize="true" maxOutputDerivativeOrder="0" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" canReturnEarlyAfterIntermediateUpdate="false" hasEventMode="false" providesEvaluateDiscreteStates="false"/>
  <UnitDefinitions>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="rad"><BaseUnit rad="1"/></Unit>
    <Unit name="rad/s"><BaseUnit s="-1" rad="1"/></Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <Float64Type name="m" unit="m"/>
    <Float64Type name="m, nominal 1" unit="m" nominal="1"/>
    <Float64Type name="m/s" unit="m/s"/>
    <Float64Type name="rad" unit="rad"/>
    <Float64Type name="rad, nominal 1" unit="rad" nominal="1"/>
    <Float64Type name="rad/s" unit="rad/s"/>
  </TypeDefinitions>
  <LogCategories>
    <Category name="logStatusWarning" description="Warnings: questionable parameters, e.g. an unstable gain combination"/>
    <Category name="logStatusError" description="Errors: illegal call sequences, bad arguments, rejected values (always reported)"/>
    <Category name="logStatusFatal" description="Fatal errors: an internal failure; the instance must be freed (always reported)"/>
    <Category name="logStatusInfo" description="Informational messages: initialization, reset"/>
    <Category name="logAll" description="All of the above"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="60" stepSize="0.01"/>
  <ModelVariables>
    <Float64 name="time" valueReference="21" causality="independent" variability="continuous" description="Simulation time"/>
    <Float64 name="R" valueReference="0" description="Radius of the spherical shell (&gt; 0)" causality="parameter" variability="fixed" initial="exact" start="0.3" declaredType="m"/>
    <Float64 name="beta_max" valueReference="1" description="Mechanical stop of the lean angle, 0 &lt; beta_max &lt; pi/2" causality="parameter" variability="fixed" initial="exact" start="1.2" declaredType="rad"/>
    <Float64 name="x0" valueReference="2" description="Initial x of the sphere&apos;s centre" causality="parameter" variability="fixed" initial="exact" start="0" declaredType="m"/>
    <Float64 name="y0" valueReference="3" description="Initial y of the sphere&apos;s centre" causality="parameter" variability="fixed" initial="exact" start="0" declaredType="m"/>
    <Float64 name="psi0" valueReference="4" description="Initial yaw (heading) psi" causality="parameter" variability="fixed" initial="exact" start="0" declaredType="rad"/>
    <Float64 name="beta0" valueReference="5" description="Initial lean beta, |beta0| &lt;= beta_max" causality="parameter" variability="fixed" initial="exact" start="0" declaredType="rad"/>
    <Float64 name="phi0" valueReference="6" description="Initial roll phi" causality="parameter" variability="fixed" initial="exact" start="0" declaredType="rad"/>
    <Float64 name="motor1_speed" valueReference="7" description="u1 = phi_dot: drive motor speed (rolls the shell)" causality="input" variability="continuous" start="0" declaredType="rad/s"/>
    <Float64 name="motor2_speed" valueReference="8" description="u2 = beta_dot: steer motor speed (leans the shell)" causality="input" variability="continuous" start="0" declaredType="rad/s"/>
    <Float64 name="slip_vx" valueReference="9" description="Ground drift added to x_dot" causality="input" variability="continuous" start="0" declaredType="m/s"/>
    <Float64 name="slip_vy" valueReference="10" description="Ground drift added to y_dot" causality="input" variability="continuous" start="0" declaredType="m/s"/>
    <Float64 name="x" valueReference="11" description="x of the sphere&apos;s centre" causality="output" variability="continuous" initial="calculated" declaredType="m, nominal 1"/>
    <Float64 name="y" valueReference="12" description="y of the sphere&apos;s centre" causality="output" variability="continuous" initial="calculated" declaredType="m, nominal 1"/>
    <Float64 name="psi" valueReference="13" description="Yaw psi (not wrapped)" causality="output" variability="continuous" initial="calculated" declaredType="rad, nominal 1"/>
    <Float64 name="beta" valueReference="14" description="Lean beta" causality="output" variability="continuous" initial="calculated" declaredType="rad, nominal 1"/>
    <Float64 name="phi" valueReference="15" description="Roll phi" causality="output" variability="continuous" initial="calculated" declaredType="rad, nominal 1"/>
    <Float64 name="der(x)" valueReference="16" description="x_dot" causality="local" variability="continuous" initial="calculated" declaredType="m/s" derivative="11"/>
    <Float64 name="der(y)" valueReference="17" description="y_dot" causality="local" variability="continuous" initial="calculated" declaredType="m/s" derivative="12"/>
    <Float64 name="der(psi)" valueReference="18" description="psi_dot" causality="local" variability="continuous" initial="calculated" declaredType="rad/s" derivative="13"/>
    <Float64 name="der(beta)" valueReference="19" description="beta_dot: motor2_speed, or 0 while the lean is held at a stop" causality="local" variability="continuous" initial="calculated" declaredType="rad/s" derivative="14"/>
    <Float64 name="der(phi)" valueReference="20" description="phi_dot" causality="local" variability="continuous" initial="calculated" declaredType="rad/s" derivative="15"/>
    <Float64 name="eventIndicator0" valueReference="22" causality="local" variability="continuous" initial="calculated" description="Event indicator 0: an event where it crosses zero"/>
    <Float64 name="eventIndicator1" valueReference="23" causality="local" variability="continuous" initial="calculated" description="Event indicator 1: an event where it crosses zero"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="11" dependencies=""/>
    <Output valueReference="12" dependencies=""/>
    <Output valueReference="13" dependencies=""/>
    <Output valueReference="14" dependencies=""/>
    <Output valueReference="15" dependencies=""/>
    <ContinuousStateDerivative valueReference="16" dependencies="7 8 9 13 14"/>
    <ContinuousStateDerivative valueReference="17" dependencies="7 8 10 13 14"/>
    <ContinuousStateDerivative valueReference="18" dependencies="7 14"/>
    <ContinuousStateDerivative valueReference="19" dependencies="8"/>
    <ContinuousStateDerivative valueReference="20" dependencies="7"/>
    <InitialUnknown valueReference="11" dependencies="2"/>
    <InitialUnknown valueReference="12" dependencies="3"/>
    <InitialUnknown valueReference="13" dependencies="4"/>
    <InitialUnknown valueReference="14" dependencies="5"/>
    <InitialUnknown valueReference="15" dependencies="6"/>
    <InitialUnknown valueReference="16" dependencies="4 5 7 8 9"/>
    <InitialUnknown valueReference="17" dependencies="4 5 7 8 10"/>
    <InitialUnknown valueReference="18" dependencies="5 7"/>
    <InitialUnknown valueReference="19" dependencies="8"/>
    <InitialUnknown valueReference="20" dependencies="7"/>
    <EventIndicator valueReference="22"/>
    <EventIndicator valueReference="23"/>
  </ModelStructure>
</fmiModelDescription>
