<?xml version="1.0" encoding="UTF-8"?>
<fmiBuildDescription fmiVersion="3.0">
  <BuildConfiguration modelIdentifier="odin" description="ODIN plant, FMI 3.0 Model Exchange and Co-Simulation">
    <SourceFileSet language="C99">
      <SourceFile name="model.c"/>
      <SourceFile name="thruster_curve.c"/>
      <SourceFile name="variables.c"/>
      <SourceFile name="fmu.c"/>
      <SourceFile name="fmi3.c"/>
    </SourceFileSet>
  </BuildConfiguration>
</fmiBuildDescription>
