<?xml version="1.0"?>
<!-- Maraal's thrust, along body x through the CG (the paper's Eq. 16): one family of
     thrust laws holding both fidelity levels' laws (wind_factory/model/propulsion.py is the
     in-house model's copy of it), with f = maraal/thrust/propeller-fraction in [0, 1]:
       T = (1 - f) throttle T_max + f 0.5 rho S_prop C_prop ((k_motor throttle)^2 - V^2)
     f = 0 (the paper-equivalent level, maraal_paper.xml): T = throttle x T_max.
     f = 1 (the full level, maraal.xml): the propeller model of Beard & McLain,
     "Small Unmanned Aircraft" (2012), Eq. 4.18, which falls with airspeed V and density rho.
     Values between blend the two (airframe randomisation spans the real propeller with it:
     build_dataset.py, option randomise); every parameter is a property set at run time. Parameters in SI; the force function
     returns lbf (JSBSim's unit) with JSBSim's own lbf: 1 lbf = 1 slug ft/s^2 = 0.45359237 x 32.174049 x
     0.3048 N, so 1 N = 0.2248089400 lbf (wind_factory.jsbsim_io.LBF_TO_N). -->
<external_reactions>
  <property value="80.0">maraal/thrust/max-N</property>
  <property value="0.10">maraal/propeller/disk-area-m2</property>
  <property value="1.0">maraal/propeller/C-prop</property>
  <property value="50.0">maraal/propeller/k-motor-mps</property>

  <force name="thrust" frame="BODY">
    <function>
      <product>
        <value>0.2248089400</value>
        <sum>
          <product>
            <difference> <value>1.0</value> <property>maraal/thrust/propeller-fraction</property> </difference>
            <property>fcs/throttle-pos-norm</property>
            <property>maraal/thrust/max-N</property>
          </product>
          <product>
            <property>maraal/thrust/propeller-fraction</property>
            <value>0.5</value>
            <property>atmosphere/rho-slugs_ft3</property>
            <value>515.3788255</value>
            <property>maraal/propeller/disk-area-m2</property>
            <property>maraal/propeller/C-prop</property>
            <difference>
              <pow>
                <product>
                  <property>maraal/propeller/k-motor-mps</property>
                  <property>fcs/throttle-pos-norm</property>
                </product>
                <value>2</value>
              </pow>
              <pow>
                <product> <property>velocities/vt-fps</property> <value>0.3048</value> </product>
                <value>2</value>
              </pow>
            </difference>
          </product>
        </sum>
      </product>
    </function>
    <location unit="M"> <x> 0.80 </x> <y> 0.0 </y> <z> 0.0 </z> </location>
    <direction> <x> 1.0 </x> <y> 0.0 </y> <z> 0.0 </z> </direction>
  </force>
</external_reactions>
