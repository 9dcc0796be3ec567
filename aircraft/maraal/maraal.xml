<?xml version="1.0"?>
<!-- Maraal, the paper's test UAV (IIT Kanpur solar LALE UAV), at wind-factory's FULL
     fidelity level: Beard & McLain propeller thrust (falls with airspeed and density),
     lift with stall, JSBSim's default rotating WGS84 Earth with J2 gravity.
     The paper-equivalent level of the same airframe is the model `maraal_paper`
     (aircraft/maraal_paper/), built from the same component files.
     Every number's provenance: README.md beside this file. -->
<fdm_config name="maraal" version="2.0" release="ALPHA">
  <fileheader>
    <author>wind-factory</author>
    <filecreationdate>2026-12-13</filecreationdate>
    <version>1.0</version>
    <description>Maraal solar LALE UAV, full fidelity level</description>
  </fileheader>
  <metrics file="metrics.xml"/>
  <mass_balance file="mass_balance.xml"/>
  <ground_reactions file="ground_reactions.xml"/>
  <external_reactions file="thrust.xml"/>
  <propulsion file="propulsion.xml"/>
  <system name="fidelity">
    <!-- 1: full level. The paper-equivalent model maraal_paper sets 0. -->
    <property value="1">maraal/fidelity/full</property>
    <!-- the thrust law of this level in the family of thrust.xml (propeller) -->
    <property value="1">maraal/thrust/propeller-fraction</property>
  </system>
  <flight_control file="flight_control.xml"/>
  <aerodynamics file="aerodynamics.xml"/>
</fdm_config>
