<!-- sgim's MujocoArm: a 3-joint arm in the vertical x-z plane on a pedestal, holding a ball up in the air.
     Position servos with force limits drive the joints; a weld equality ("grip") holds the ball in the hand
     until the policy switches it off. Only the ball collides (with the floor and the shelf behind the arm):
     the arm's geoms have contype = conaffinity = 0, so it can sweep through the shelf without jamming.
     The arm's bodies are gravity-compensated (gravcomp), so a servo holds its target. The ball and the shelf
     have a small rolling friction (0.001): a ball set down on the shelf stays put, one that lands on it
     rolling rolls on and off (random movements leave it on the shelf in 0.07 % of movements). -->
<mujoco model="sgim_arm">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="implicitfast"/>
  <visual>
    <global offwidth="960" offheight="720" azimuth="90" elevation="-5"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.5 0.5 0.5"/>
  </visual>
  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.95 0.97 1" rgb2="0.7 0.8 0.9" width="64" height="64"/>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.85 0.85 0.85" rgb2="0.75 0.75 0.75" width="64"
             height="64"/>
    <material name="grid" texture="grid" texrepeat="24 24"/>
  </asset>
  <default>
    <joint type="hinge" axis="0 -1 0" damping="0.2" armature="0.01"/>
    <geom contype="0" conaffinity="0" rgba="0.3 0.45 0.7 1"/>
  </default>
  <worldbody>
    <light pos="0.5 -3 3" dir="0 1 -1" diffuse="0.8 0.8 0.8"/>
    <camera name="side" pos="0.0 -6 1.5" xyaxes="1 0 0 0 0 1" fovy="55"/>
    <camera name="near" pos="0.0 -2.6 0.9" xyaxes="1 0 0 0 0 1" fovy="50"/>
    <geom name="floor" type="plane" size="12 12 0.1" material="grid" contype="1" conaffinity="1" condim="3"
          friction="0.8 0.005 0.0001"/>
    <geom name="pedestal" type="cylinder" pos="0 0 0.375" size="0.07 0.375" rgba="0.4 0.4 0.4 1"/>
    <geom name="shelf" type="box" pos="-0.5 0 0.45" size="0.2 0.25 0.45" contype="1" conaffinity="1" condim="6"
          friction="1 0.02 0.001" rgba="0.6 0.45 0.3 1"/>
    <body name="upper" pos="0 0 0.75" gravcomp="1">
      <joint name="shoulder" range="-1.0 3.0"/>
      <geom type="capsule" fromto="0 0 0 0.4 0 0" size="0.035" mass="1.0"/>
      <body name="fore" pos="0.4 0 0" gravcomp="1">
        <joint name="elbow" range="-2.5 2.5"/>
        <geom type="capsule" fromto="0 0 0 0.35 0 0" size="0.03" mass="0.6"/>
        <body name="hand" pos="0.35 0 0" gravcomp="1">
          <joint name="wrist" range="-2.5 2.5"/>
          <geom type="capsule" fromto="0 0 0 0.11 0 0" size="0.025" mass="0.3"/>
          <site name="palm" pos="0.16 0 0" size="0.01"/>
        </body>
      </body>
    </body>
    <body name="ball" pos="0.491675 0 1.515739" quat="0.877583 0 -0.479426 0">
      <freejoint name="ball"/>
      <geom name="ball" type="sphere" size="0.04" mass="0.1" contype="1" conaffinity="1" condim="6"
            friction="1 0.02 0.001" rgba="0.85 0.2 0.15 1"/>
    </body>
  </worldbody>
  <equality>
    <weld name="grip" body1="hand" body2="ball" relpose="0.16 0 0 1 0 0 0"/>
  </equality>
  <actuator>
    <position name="shoulder" joint="shoulder" kp="120" dampratio="1" forcerange="-30 30" ctrlrange="-1.0 3.0"/>
    <position name="elbow" joint="elbow" kp="60" dampratio="1" forcerange="-15 15" ctrlrange="-2.5 2.5"/>
    <position name="wrist" joint="wrist" kp="20" dampratio="1" forcerange="-5 5" ctrlrange="-2.5 2.5"/>
  </actuator>
  <keyframe>
    <!-- the start: every joint in the middle of its range (the arm straight, 1 rad above the horizontal),
         the ball in the hand 1.52 m above the floor -->
    <key name="start" qpos="1 0 0 0.491675 0 1.515739 0.877583 0 -0.479426 0" ctrl="1 0 0"/>
  </keyframe>
  <sensor>
    <framepos name="hand" objtype="site" objname="palm"/>
    <contact name="ball_floor" geom1="ball" geom2="floor" data="found"/>
    <contact name="ball_shelf" geom1="ball" geom2="shelf" data="found"/>
  </sensor>
</mujoco>
