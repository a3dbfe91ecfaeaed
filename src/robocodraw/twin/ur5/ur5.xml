<!-- The UR5 for robocodraw's digital twin: derived from example-robot-data's ur_description/urdf/ur5_robot.urdf
     (BSD; see LICENSE and README.md here) by MuJoCo's URDF import, then edited by hand: the world frame is the
     controller's base frame (the URDF's "base" link, pi about z from base_link), bodies are gravity-compensated
     (the real controller compensates gravity), each joint has a position servo with velocity feedforward, and tool0 (the flange, the DH
     model's TCP without a tool) is where robocodraw.twin.model attaches the pen. -->
<mujoco model="ur5">
  <compiler angle="radian" meshdir="meshes" autolimits="true"/>
  <option timestep="0.0005" integrator="implicitfast"/>

  <default>
    <joint armature="0.1" damping="1"/>
    <geom contype="1" conaffinity="1" rgba="0.7 0.72 0.75 1" group="2"/>
    <!-- Each joint's servo: a position loop (kp, N m/rad) with velocity feedforward through a velocity loop
         (kv, N m s/rad), as an industrial joint controller; stiff enough that the pen tip follows within a
         fraction of a millimetre at drawing speeds (set on each actuator: the shortcuts share one default). -->
  </default>

  <asset>
    <mesh name="base" file="base.stl"/>
    <mesh name="shoulder" file="shoulder.stl"/>
    <mesh name="upperarm" file="upperarm.stl"/>
    <mesh name="forearm" file="forearm.stl"/>
    <mesh name="wrist1" file="wrist1.stl"/>
    <mesh name="wrist2" file="wrist2.stl"/>
    <mesh name="wrist3" file="wrist3.stl"/>
  </asset>

  <worldbody>
    <body name="base_link" quat="0 0 0 1">
      <inertial pos="0 0 0" quat="0.5 0.5 -0.5 0.5" mass="4" diaginertia="0.0072 0.00443333 0.00443333"/>
      <geom name="base" type="mesh" mesh="base"/>
      <body name="shoulder_link" pos="0 0 0.089159" gravcomp="1">
        <inertial pos="0 0 0" mass="3.7" diaginertia="0.0102675 0.0102675 0.00666"/>
        <joint name="shoulder_pan_joint" range="-6.28319 6.28319" actuatorfrcrange="-150 150"/>
        <geom name="shoulder" type="mesh" mesh="shoulder"/>
        <body name="upper_arm_link" pos="0 0.13585 0" quat="0.707107 0 0.707107 0" gravcomp="1">
          <inertial pos="0 0 0.28" mass="8.393" diaginertia="0.226891 0.226891 0.0151074"/>
          <joint name="shoulder_lift_joint" range="-6.28319 6.28319" actuatorfrcrange="-150 150" axis="0 1 0"/>
          <geom name="upper_arm" type="mesh" mesh="upperarm"/>
          <body name="forearm_link" pos="0 -0.1197 0.425" gravcomp="1">
            <inertial pos="0 0 0.25" mass="2.275" diaginertia="0.0494433 0.0494433 0.004095"/>
            <joint name="elbow_joint" range="-3.14159 3.14159" actuatorfrcrange="-150 150" axis="0 1 0"/>
            <geom name="forearm" type="mesh" mesh="forearm"/>
            <body name="wrist_1_link" pos="0 0 0.39225" quat="0.707107 0 0.707107 0" gravcomp="1">
              <inertial pos="0 0 0" quat="0.5 0.5 -0.5 0.5" mass="1.219" diaginertia="0.21942 0.111173 0.111173"/>
              <joint name="wrist_1_joint" range="-6.28319 6.28319" actuatorfrcrange="-28 28" axis="0 1 0"/>
              <geom name="wrist_1" type="mesh" mesh="wrist1"/>
              <body name="wrist_2_link" pos="0 0.093 0" gravcomp="1">
                <inertial pos="0 0 0" quat="0.5 0.5 -0.5 0.5" mass="1.219" diaginertia="0.21942 0.111173 0.111173"/>
                <joint name="wrist_2_joint" range="-6.28319 6.28319" actuatorfrcrange="-28 28"/>
                <geom name="wrist_2" type="mesh" mesh="wrist2"/>
                <body name="wrist_3_link" pos="0 0 0.09465" gravcomp="1">
                  <inertial pos="0 0 0" quat="0.5 0.5 -0.5 0.5" mass="0.1879" diaginertia="0.033822 0.0171365 0.0171365"/>
                  <joint name="wrist_3_joint" range="-6.28319 6.28319" actuatorfrcrange="-28 28" axis="0 1 0"/>
                  <geom name="wrist_3" type="mesh" mesh="wrist3"/>
                  <body name="tool0" pos="0 0.0823 0" quat="0.707107 -0.707107 0 0" gravcomp="1"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position name="shoulder_pan" joint="shoulder_pan_joint" kp="50000" forcerange="-150 150"/>
    <position name="shoulder_lift" joint="shoulder_lift_joint" kp="50000" forcerange="-150 150"/>
    <position name="elbow" joint="elbow_joint" kp="50000" forcerange="-150 150"/>
    <position name="wrist_1" joint="wrist_1_joint" kp="50000" forcerange="-28 28"/>
    <position name="wrist_2" joint="wrist_2_joint" kp="50000" forcerange="-28 28"/>
    <position name="wrist_3" joint="wrist_3_joint" kp="50000" forcerange="-28 28"/>
    <velocity name="shoulder_pan_speed" joint="shoulder_pan_joint" kv="2000"/>
    <velocity name="shoulder_lift_speed" joint="shoulder_lift_joint" kv="2000"/>
    <velocity name="elbow_speed" joint="elbow_joint" kv="2000"/>
    <velocity name="wrist_1_speed" joint="wrist_1_joint" kv="2000"/>
    <velocity name="wrist_2_speed" joint="wrist_2_joint" kv="2000"/>
    <velocity name="wrist_3_speed" joint="wrist_3_joint" kv="2000"/>
  </actuator>
</mujoco>
