<!--
  The DC-motor pendulum of Grondman, Busoniu and Babuska (CDC 2012), constants as in the
  authors' code (libacrl, include/acrl_simmodels.h):

    J*phi_ddot = m*g*l*sin(phi) - (b + K^2/R)*phi_dot + (K/R)*u

  J = 1.91e-4 kg m^2 (mass m = 0.055 kg at l = 0.042 m, i.e. m*l^2 = 9.702e-5, plus the
  rotor, modelled as the joint armature 9.397990e-5 and a 1e-10 point-mass inertia),
  b = 3e-6, K = 0.0536, R = 9.5, g = 9.81.  phi = 0 is upright (unstable), phi = pi hangs down.
  The control is the motor voltage u in [-3, 3] V; the actuator force is u, clamped by
  forcerange, and the gear K/R turns it into the torque (K/R)*u (at most 0.0169 N m, below
  m*g*l = 0.0227 N m, so the pendulum must be swung up).  Back-EMF and viscous friction
  together are the joint damping b + K^2/R = 3.0541684e-4 N m s/rad.
  One control step of 0.03 s is 10 RK4 steps of 3 ms with the input held (zero-order hold).
-->
<mujoco model="dc_motor_pendulum">
  <compiler angle="radian" inertiafromgeom="false"/>

  <option timestep="0.003" integrator="RK4" gravity="0 0 -9.81">
    <flag contact="disable" constraint="disable"/>
  </option>

  <visual>
    <global offwidth="1280" offheight="960"/>
    <quality shadowsize="1024" offsamples="4"/>
    <headlight ambient="0.45 0.45 0.45" diffuse="0.6 0.6 0.6" specular="0.1 0.1 0.1"/>
    <map znear="0.01" zfar="20"/>
  </visual>

  <asset>
    <texture name="skybox" type="skybox" builtin="gradient" rgb1="0.42 0.55 0.70"
             rgb2="0.08 0.10 0.16" width="256" height="256"/>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.20 0.24 0.28"
             rgb2="0.26 0.30 0.34" width="256" height="256" mark="edge" markrgb="0.35 0.40 0.45"/>
    <material name="grid" texture="grid" texrepeat="8 8" reflectance="0.1"/>
    <material name="housing" rgba="0.22 0.24 0.28 1" specular="0.4" shininess="0.5"/>
    <material name="shaft" rgba="0.75 0.75 0.78 1" specular="0.8" shininess="0.8"/>
    <material name="arm" rgba="0.90 0.55 0.15 1" specular="0.3" shininess="0.4"/>
    <material name="bob" rgba="0.80 0.15 0.15 1" specular="0.5" shininess="0.6"/>
    <material name="marker" rgba="0.95 0.95 0.95 1"/>
  </asset>

  <default>
    <geom contype="0" conaffinity="0"/>
  </default>

  <worldbody>
    <light name="light" pos="0 -0.3 0.5" dir="0 0.5 -1" diffuse="0.7 0.7 0.7"/>
    <geom name="floor" type="plane" size="0.5 0.5 0.01" material="grid"/>
    <geom name="stand" type="box" pos="0 0.02 0.05" size="0.012 0.006 0.05" material="housing"/>
    <geom name="motor" type="cylinder" fromto="0 0.008 0.1 0 0.03 0.1" size="0.014"
          material="housing"/>
    <geom name="top_marker" type="cylinder" fromto="0 0.0305 0.141 0 0.0305 0.145" size="0.002"
          material="marker"/>
    <camera name="fixed" pos="0 -0.22 0.1" xyaxes="1 0 0 0 0 1" fovy="45"/>
    <camera name="tracking" mode="targetbody" target="pendulum" pos="0.12 -0.28 0.2" fovy="45"/>
    <body name="pendulum" pos="0 0 0.1">
      <joint name="hinge" type="hinge" axis="0 1 0" damping="0.000305416842105263"
             armature="0.0000939799"/>
      <inertial pos="0 0 0.042" mass="0.055" diaginertia="1e-10 1e-10 1e-10"/>
      <geom name="hub" type="cylinder" fromto="0 -0.004 0 0 0.008 0" size="0.006" material="shaft"/>
      <geom name="arm" type="capsule" fromto="0 0 0 0 0 0.042" size="0.003" material="arm"/>
      <geom name="bob" type="sphere" pos="0 0 0.042" size="0.008" material="bob"/>
    </body>
  </worldbody>

  <actuator>
    <motor name="motor" joint="hinge" gear="0.00564210526315789" ctrllimited="true"
           ctrlrange="-3 3" forcelimited="true" forcerange="-3 3"/>
  </actuator>

  <!-- Units the model states, for labels (render's overlay): the control is a voltage. -->
  <custom>
    <text name="unit:motor" data="V"/>
  </custom>
</mujoco>
