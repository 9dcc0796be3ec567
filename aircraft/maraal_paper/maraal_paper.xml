<?xml version="1.0"?>
<!-- Maraal at wind-factory's PAPER-EQUIVALENT fidelity level: exactly the physics of the
     paper's Eqs. 1-24 (linear aerodynamics, thrust proportional to throttle) on a spherical,
     non-rotating planet with constant gravity. Same component files as aircraft/maraal/.

     Constant gravity: JSBSim has no constant-g model, so the planet is a sphere of radius
     6.371e9 m (1000 x Earth) with GM = g0 R^2, g0 = 9.80665 m/s^2: g = GM/(R+h)^2 then
     varies by 2h/R = 6.3e-7 relative between sea level and 2000 m. The in-house model
     reads this same element and uses the same inverse-square law, so the two agree
     exactly; see wind_factory/gravity.py. -->
<fdm_config name="maraal_paper" version="2.0" release="ALPHA">
  <fileheader>
    <author>wind-factory</author>
    <filecreationdate>2026-12-13</filecreationdate>
    <version>1.0</version>
    <description>Maraal solar LALE UAV, paper-equivalent fidelity level</description>
  </fileheader>
  <planet name="flat-constant-g">
    <semimajor_axis unit="M"> 6.371e9 </semimajor_axis>
    <semiminor_axis unit="M"> 6.371e9 </semiminor_axis>
    <rotation_rate unit="RAD/SEC"> 0.0 </rotation_rate>
    <!-- GM = 32.174049 ft/s^2 x (6.371e9 m x 3.2808399 ft/m)^2 -->
    <GM unit="FT3/SEC2"> 1.4056946924e22 </GM>
    <J2> 0.0 </J2>
  </planet>
  <metrics file="../maraal/metrics.xml"/>
  <mass_balance file="../maraal/mass_balance.xml"/>
  <ground_reactions file="../maraal/ground_reactions.xml"/>
  <external_reactions file="../maraal/thrust.xml"/>
  <propulsion file="../maraal/propulsion.xml"/>
  <system name="fidelity">
    <property value="0">maraal/fidelity/full</property>
    <!-- the thrust law of this level in the family of thrust.xml (T = throttle x T_max) -->
    <property value="0">maraal/thrust/propeller-fraction</property>
  </system>
  <flight_control file="../maraal/flight_control.xml"/>
  <aerodynamics file="../maraal/aerodynamics.xml"/>
</fdm_config>
