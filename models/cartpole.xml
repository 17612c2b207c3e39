<!--
  A cart-pole with a force-limited motor, for swing-up from hanging down.

    (M + m) x_ddot + m l cos(th) th_ddot - m l sin(th) th_dot^2 = F - b_x x_dot
    m l cos(th) x_ddot + (m l^2 + I) th_ddot - m g l sin(th)    = -b_th th_dot

  Cart mass M = 1 kg on an unlimited frictionless-but-damped track (b_x = 0.1 N s/m), pole
  mass m = 0.1 kg with its centre of mass l = 0.5 m from the pivot and inertia about it
  I = m (2 l)^2 / 12 = 0.0083333 kg m^2 (a uniform rod 1 m long), pivot damping
  b_th = 0.001 N m s/rad, g = 9.81.  th = 0 is upright (unstable), th = pi hangs down; x is
  the cart position.  The control u in [-1, 1] is the motor command; the actuator force is u,
  clamped by forcerange, and the gear turns it into the force on the cart F = 10 u N (at most
  10 N).  One control step of 0.05 s is 10 RK4 steps of 5 ms with the input held.
-->
<mujoco model="cartpole">
  <compiler angle="radian" inertiafromgeom="false"/>

  <option timestep="0.005" integrator="RK4" gravity="0 0 -9.81">
    <flag contact="disable" constraint="disable"/>
  </option>

  <visual>
    <global offwidth="1280" offheight="960"/>
    <quality shadowsize="1024" offsamples="4"/>
    <headlight ambient="0.45 0.45 0.45" diffuse="0.6 0.6 0.6" specular="0.1 0.1 0.1"/>
    <map znear="0.01" zfar="50"/>
  </visual>

  <asset>
    <texture name="skybox" type="skybox" builtin="gradient" rgb1="0.42 0.55 0.70"
             rgb2="0.08 0.10 0.16" width="256" height="256"/>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.20 0.24 0.28"
             rgb2="0.26 0.30 0.34" width="256" height="256" mark="edge" markrgb="0.35 0.40 0.45"/>
    <material name="grid" texture="grid" texrepeat="20 4" reflectance="0.1"/>
    <material name="rail" rgba="0.55 0.57 0.60 1" specular="0.6" shininess="0.6"/>
    <material name="cart" rgba="0.22 0.24 0.28 1" specular="0.4" shininess="0.5"/>
    <material name="pole" rgba="0.90 0.55 0.15 1" specular="0.3" shininess="0.4"/>
    <material name="tip" rgba="0.80 0.15 0.15 1" specular="0.5" shininess="0.6"/>
  </asset>

  <default>
    <geom contype="0" conaffinity="0"/>
  </default>

  <worldbody>
    <light name="light" pos="0 -2 4" dir="0 0.5 -1" diffuse="0.7 0.7 0.7"/>
    <geom name="floor" type="plane" pos="0 0 -1.2" size="10 2 0.01" material="grid"/>
    <geom name="rail" type="capsule" fromto="-10 0.06 0 10 0.06 0" size="0.015" material="rail"/>
    <camera name="fixed" pos="0 -5 0.3" xyaxes="1 0 0 0 0 1" fovy="45"/>
    <camera name="tracking" mode="trackcom" pos="0 -5 0.3" xyaxes="1 0 0 0 0 1" fovy="45"/>
    <body name="cart" pos="0 0 0">
      <joint name="slider" type="slide" axis="1 0 0" damping="0.1"/>
      <inertial pos="0 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>
      <geom name="cart" type="box" size="0.2 0.05 0.08" material="cart"/>
      <body name="pole" pos="0 -0.07 0">
        <joint name="hinge" type="hinge" axis="0 1 0" damping="0.001"/>
        <inertial pos="0 0 0.5" mass="0.1" diaginertia="0.00833333333333333 0.00833333333333333 1e-6"/>
        <geom name="pole" type="capsule" fromto="0 0 0 0 0 1" size="0.02" material="pole"/>
        <geom name="tip" type="sphere" pos="0 0 1" size="0.04" material="tip"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor name="motor" joint="slider" gear="10" ctrllimited="true" ctrlrange="-1 1"
           forcelimited="true" forcerange="-1 1"/>
  </actuator>
</mujoco>
