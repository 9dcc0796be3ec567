<?xml version="1.0"?>
<!-- Maraal mass and inertia (SI). With JSBSim's default negated_crossproduct_inertia="true",
     <ixz> is minus the integral of x z dm (body axes): -0.12 here is I_xz = +0.12 kg m^2
     in the paper's Eqs. 4-6 (nose-down principal axis, as on most aircraft). The sign is
     tested against JSBSim's response to a pure rolling moment in tests/test_dynamics.py. -->
<mass_balance>
  <ixx unit="KG*M2"> 3.00 </ixx>
  <iyy unit="KG*M2"> 1.73 </iyy>
  <izz unit="KG*M2"> 4.11 </izz>
  <ixz unit="KG*M2"> -0.12 </ixz>
  <emptywt unit="KG"> 12.0 </emptywt>
  <location name="CG" unit="M"> <x> 0.80 </x> <y> 0.0 </y> <z> 0.0 </z> </location>
  <!-- A payload point mass, empty by default: its weight and location are set at run time
       to move the mass, CG and inertia (airframe randomisation, wind_factory/randomise.py:
       inertia/pointmass-weight-lbs[0], inertia/pointmass-location-{X,Z}-inches[0]). At
       weight 0 JSBSim's mass, CG and inertia are those above bit for bit. -->
  <pointmass name="payload">
    <weight unit="KG"> 0.0 </weight>
    <location unit="M"> <x> 0.80 </x> <y> 0.0 </y> <z> 0.0 </z> </location>
  </pointmass>
</mass_balance>
