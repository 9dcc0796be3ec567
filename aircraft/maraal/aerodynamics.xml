<?xml version="1.0"?>
<!-- Maraal aerodynamics: the paper's Eqs. 17, 19-21 and 24, plus the moment coefficients
     the paper needs but never gives (docs/paper-departures.md §2). Coefficients are declared below as
     properties (the single source the in-house model reads, see wind_factory/model/airframe.py);
     provenance: README.md beside this file. Full level only (maraal/fidelity/full = 1):
     lift blends into flat-plate lift past stall (Beard and McLain 2012, Eq. 4.9). -->
<aerodynamics>
  <!-- The range JSBSim's trim searches alpha in. Past ~12 deg the full level's lift
       blends into stall (alpha0 = 14 deg); with the default -5..20 deg the search would
       bracket the stalled branch and report wdot untrimmable. -->
  <alphalimits unit="DEG"> <min>-5.0</min> <max>12.0</max> </alphalimits>
  <property value="0.28">maraal/aero/CL0</property> <!-- lift at zero alpha -->
  <property value="5.41">maraal/aero/CLalpha</property> <!-- per rad -->
  <property value="0.36">maraal/aero/CLde</property> <!-- per rad -->
  <property value="4.5">maraal/aero/CLq</property> <!-- per unit q c/2V -->
  <property value="1.5">maraal/aero/CLalphadot</property> <!-- per unit alphadot c/2V -->
  <property value="0.03">maraal/aero/CD0</property> <!-- parasite drag -->
  <property value="0.85">maraal/aero/oswald-e</property> <!-- Oswald efficiency -->
  <property value="0.0">maraal/aero/CY0</property>
  <property value="-0.25">maraal/aero/CYbeta</property> <!-- per rad -->
  <property value="0.0">maraal/aero/CYda</property> <!-- per rad -->
  <property value="0.12">maraal/aero/CYdr</property> <!-- per rad -->
  <property value="-0.03">maraal/aero/CYp</property> <!-- per unit p b/2V -->
  <property value="0.15">maraal/aero/CYr</property> <!-- per unit r b/2V -->
  <property value="-0.05">maraal/aero/CYbetadot</property> <!-- per unit betadot b/2V -->
  <property value="0.0">maraal/aero/Cl0</property>
  <property value="-0.06">maraal/aero/Clbeta</property> <!-- per rad -->
  <property value="-0.55">maraal/aero/Clp</property> <!-- per unit p b/2V -->
  <property value="0.14">maraal/aero/Clr</property> <!-- per unit r b/2V -->
  <property value="0.15">maraal/aero/Clda</property> <!-- per rad -->
  <property value="0.005">maraal/aero/Cldr</property> <!-- per rad -->
  <property value="-0.02338">maraal/aero/Cm0</property>
  <property value="-0.38">maraal/aero/Cmalpha</property> <!-- per rad -->
  <property value="-3.6">maraal/aero/Cmq</property> <!-- per unit q c/2V -->
  <property value="-1.5">maraal/aero/Cmalphadot</property> <!-- per unit alphadot c/2V -->
  <property value="-0.5">maraal/aero/Cmde</property> <!-- per rad -->
  <property value="0.0">maraal/aero/Cn0</property>
  <property value="0.065">maraal/aero/Cnbeta</property> <!-- per rad -->
  <property value="-0.03">maraal/aero/Cnp</property> <!-- per unit p b/2V -->
  <property value="-0.1">maraal/aero/Cnr</property> <!-- per unit r b/2V -->
  <property value="-0.011">maraal/aero/Cnda</property> <!-- per rad -->
  <property value="-0.075">maraal/aero/Cndr</property> <!-- per rad -->
  <property value="50.0">maraal/aero/stall-M</property> <!-- full level only: blend steepness -->
  <property value="0.2443">maraal/aero/stall-alpha0-rad</property> <!-- full level only: stall alpha (14 deg) -->
  <function name="aero/maraal/c-over-2V-s"><description>c/(2V) [s], current frame</description>
    <quotient><product><value>0.5</value><property>metrics/cbarw-ft</property></product><property>velocities/vt-fps</property></quotient>
  </function>
  <function name="aero/maraal/b-over-2V-s"><description>b/(2V) [s], current frame</description>
    <quotient><product><value>0.5</value><property>metrics/bw-ft</property></product><property>velocities/vt-fps</property></quotient>
  </function>
  <function name="aero/maraal/k-induced"><description>k = 1/(pi AR e), Eq. 24 corrected (docs/paper-departures.md §6)</description>
    <quotient><value>1.0</value><product><value>3.14159265358979</value><property>maraal/aero/oswald-e</property><quotient><product><property>metrics/bw-ft</property><property>metrics/bw-ft</property></product><property>metrics/Sw-sqft</property></quotient></product></quotient>
  </function>
  <function name="aero/maraal/CL-linear"><description>Eq. 19</description>
    <sum><property>maraal/aero/CL0</property><product><property>maraal/aero/CLalpha</property><property>aero/alpha-rad</property></product><product><property>maraal/aero/CLde</property><property>fcs/elevator-pos-rad</property></product><product><property>maraal/aero/CLq</property><property>velocities/q-rad_sec</property><property>aero/maraal/c-over-2V-s</property></product><product><property>maraal/aero/CLalphadot</property><property>aero/alphadot-rad_sec</property><property>aero/maraal/c-over-2V-s</property></product></sum>
  </function>
  <function name="aero/maraal/stall-blend"><description>Beard and McLain Eq. 4.10 blending function sigma(alpha)</description>
    <quotient><sum><value>1.0</value><exp><product><value>-1.0</value><property>maraal/aero/stall-M</property><difference><property>aero/alpha-rad</property><property>maraal/aero/stall-alpha0-rad</property></difference></product></exp><exp><product><property>maraal/aero/stall-M</property><sum><property>aero/alpha-rad</property><property>maraal/aero/stall-alpha0-rad</property></sum></product></exp></sum><product><sum><value>1.0</value><exp><product><value>-1.0</value><property>maraal/aero/stall-M</property><difference><property>aero/alpha-rad</property><property>maraal/aero/stall-alpha0-rad</property></difference></product></exp></sum><sum><value>1.0</value><exp><product><property>maraal/aero/stall-M</property><sum><property>aero/alpha-rad</property><property>maraal/aero/stall-alpha0-rad</property></sum></product></exp></sum></product></quotient>
  </function>
  <function name="aero/maraal/CL"><description>lift coefficient: Eq. 19 (paper level) or blended with flat-plate lift past stall (full level)</description>
    <sum><property>aero/maraal/CL-linear</property><product><property>maraal/fidelity/full</property><property>aero/maraal/stall-blend</property><difference><product><value>2.0</value><sin><property>aero/alpha-rad</property></sin><abs><sin><property>aero/alpha-rad</property></sin></abs><cos><property>aero/alpha-rad</property></cos></product><property>aero/maraal/CL-linear</property></difference></product></sum>
  </function>
  <function name="aero/maraal/CD"><description>Eq. 20</description>
    <sum><property>maraal/aero/CD0</property><product><property>aero/maraal/k-induced</property><property>aero/maraal/CL</property><property>aero/maraal/CL</property></product></sum>
  </function>
  <function name="aero/maraal/CY"><description>Eq. 21</description>
    <sum><property>maraal/aero/CY0</property><product><property>maraal/aero/CYda</property><property>fcs/left-aileron-pos-rad</property></product><product><property>maraal/aero/CYdr</property><property>fcs/rudder-pos-rad</property></product><product><property>maraal/aero/CYbeta</property><property>aero/beta-rad</property></product><product><property>maraal/aero/CYp</property><property>velocities/p-rad_sec</property><property>aero/maraal/b-over-2V-s</property></product><product><property>maraal/aero/CYr</property><property>velocities/r-rad_sec</property><property>aero/maraal/b-over-2V-s</property></product><product><property>maraal/aero/CYbetadot</property><property>aero/betadot-rad_sec</property><property>aero/maraal/b-over-2V-s</property></product></sum>
  </function>
  <function name="aero/maraal/Cl"><description>rolling moment</description>
    <sum><property>maraal/aero/Cl0</property><product><property>maraal/aero/Clbeta</property><property>aero/beta-rad</property></product><product><property>maraal/aero/Clp</property><property>velocities/p-rad_sec</property><property>aero/maraal/b-over-2V-s</property></product><product><property>maraal/aero/Clr</property><property>velocities/r-rad_sec</property><property>aero/maraal/b-over-2V-s</property></product><product><property>maraal/aero/Clda</property><property>fcs/left-aileron-pos-rad</property></product><product><property>maraal/aero/Cldr</property><property>fcs/rudder-pos-rad</property></product></sum>
  </function>
  <function name="aero/maraal/Cm"><description>pitching moment</description>
    <sum><property>maraal/aero/Cm0</property><product><property>maraal/aero/Cmalpha</property><property>aero/alpha-rad</property></product><product><property>maraal/aero/Cmq</property><property>velocities/q-rad_sec</property><property>aero/maraal/c-over-2V-s</property></product><product><property>maraal/aero/Cmalphadot</property><property>aero/alphadot-rad_sec</property><property>aero/maraal/c-over-2V-s</property></product><product><property>maraal/aero/Cmde</property><property>fcs/elevator-pos-rad</property></product></sum>
  </function>
  <function name="aero/maraal/Cn"><description>yawing moment</description>
    <sum><property>maraal/aero/Cn0</property><product><property>maraal/aero/Cnbeta</property><property>aero/beta-rad</property></product><product><property>maraal/aero/Cnp</property><property>velocities/p-rad_sec</property><property>aero/maraal/b-over-2V-s</property></product><product><property>maraal/aero/Cnr</property><property>velocities/r-rad_sec</property><property>aero/maraal/b-over-2V-s</property></product><product><property>maraal/aero/Cnda</property><property>fcs/left-aileron-pos-rad</property></product><product><property>maraal/aero/Cndr</property><property>fcs/rudder-pos-rad</property></product></sum>
  </function>
  <axis name="DRAG">
    <function name="aero/force-or-moment/DRAG">
      <product><property>aero/qbar-psf</property><property>metrics/Sw-sqft</property><property>aero/maraal/CD</property></product>
    </function>
  </axis>
  <axis name="SIDE">
    <function name="aero/force-or-moment/SIDE">
      <product><property>aero/qbar-psf</property><property>metrics/Sw-sqft</property><property>aero/maraal/CY</property></product>
    </function>
  </axis>
  <axis name="LIFT">
    <function name="aero/force-or-moment/LIFT">
      <product><property>aero/qbar-psf</property><property>metrics/Sw-sqft</property><property>aero/maraal/CL</property></product>
    </function>
  </axis>
  <axis name="ROLL">
    <function name="aero/force-or-moment/ROLL">
      <product><property>aero/qbar-psf</property><property>metrics/Sw-sqft</property><property>metrics/bw-ft</property><property>aero/maraal/Cl</property></product>
    </function>
  </axis>
  <axis name="PITCH">
    <function name="aero/force-or-moment/PITCH">
      <product><property>aero/qbar-psf</property><property>metrics/Sw-sqft</property><property>metrics/cbarw-ft</property><property>aero/maraal/Cm</property></product>
    </function>
  </axis>
  <axis name="YAW">
    <function name="aero/force-or-moment/YAW">
      <product><property>aero/qbar-psf</property><property>metrics/Sw-sqft</property><property>metrics/bw-ft</property><property>aero/maraal/Cn</property></product>
    </function>
  </axis>
</aerodynamics>
