<!-- sepmj scene: the vehicle, physics options, a ground plane far below for
     context, lights and a fixed side camera. Gravity is injected by sepmj with
     the aerodynamic forces (altitude-dependent), so MuJoCo's own is zero, and so
     is its fluid model (density 0): aerodynamics are never counted twice. -->
<mujoco model="sepmj-scene">
  <include file="vehicle.xml"/>
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="Euler" gravity="0 0 0" density="0" viscosity="0">
    <flag autoreset="disable"/>
  </option>
  <!-- The ground plane would make MuJoCo's automatic extent (and so its near
       clipping plane, znear x extent) kilometres large; the vehicle is ~10 m. -->
  <statistic extent="10" center="0 0 0"/>
  <visual>
    <global offwidth="1920" offheight="1080"/>
    <map znear="0.01" zfar="20000"/>
    <quality shadowsize="2048"/>
  </visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.35 0.45 0.3" rgb2="0.3 0.4 0.25"
             width="512" height="512"/>
    <material name="ground" texture="grid" texrepeat="200 200"/>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.55 0.7 0.9" rgb2="0.15 0.3 0.6"
             width="512" height="512"/>
  </asset>
  <worldbody>
    <light name="sun" directional="true" pos="0 0 1" dir="0.3 0.3 -1" diffuse="0.9 0.9 0.9"/>
    <geom name="ground" type="plane" size="20000 20000 1" material="ground"
          contype="0" conaffinity="0" group="1"/>
  </worldbody>
</mujoco>
