<mujoco model="panda">
  <compiler angle="radian"/>

  <option integrator="implicitfast"/>

  <size nkey="1"/>

  <visual>
    <global offwidth="1280" offheight="960"/>
  </visual>

  <worldbody>
    <geom name="floor" size="3 3 0.05" type="plane" conaffinity="3" rgba="0.55 0.57 0.6 1"/>
    <camera name="front" quat="0.585532 0.396424 0.396424 0.585532" pos="1.9 0 1.1"/>
    <light name="top" pos="0.5 0 2.5"/>
    <light name="side" pos="2 -1.5 1.8" dir="-0.662266 0.529813 -0.529813" diffuse="0.3 0.3 0.3"/>
    <body name="link0">
      <inertial pos="-0.025 0 0.06" mass="2.92" diaginertia="0.01 0.01 0.01"/>
      <geom size="0.09 0.07" pos="-0.04 0 0.07" quat="0 1 0 0" type="cylinder" contype="2" group="1" rgba="0.92 0.92 0.95 1"/>
      <body name="link1" pos="0 0 0.333">
        <inertial pos="0.003875 0.002081 -0.04762" quat="0.711549 0.00634354 -0.0131122 0.702485" mass="4.97068" diaginertia="0.707137 0.703435 0.00852456"/>
        <joint name="joint1" range="-2.8973 2.8973" armature="0.1" damping="0.1" limited="true"/>
        <geom size="0.065 0.07" pos="0 0 -0.103" quat="0 1 0 0" type="capsule" contype="2" group="1" rgba="0.92 0.92 0.95 1"/>
        <body name="link2" quat="0.707107 -0.707107 0 0">
          <inertial pos="-0.003141 -0.02872 0.003495" quat="-0.168175 0.828366 -0.122878 0.520027" mass="0.646926" diaginertia="0.0310326 0.0283001 0.00273425"/>
          <joint name="joint2" range="-1.7628 1.7628" armature="0.1" damping="0.1" limited="true"/>
          <geom size="0.065 0.065" quat="0 1 0 0" type="cylinder" contype="2" group="1" rgba="0.25 0.25 0.28 1"/>
          <geom size="0.06 0.08" pos="0 -0.107 0" quat="0.707107 -0.707107 0 0" type="capsule" contype="2" group="1" rgba="0.92 0.92 0.95 1"/>
          <body name="link3" pos="0 -0.316 0" quat="0.707107 0.707107 0 0">
            <inertial pos="0.027518 0.039252 -0.066502" quat="0.662769 -0.00678333 0.252053 0.705096" mass="3.2286" diaginertia="0.0415014 0.0414793 0.00124635"/>
            <joint name="joint3" range="-2.8973 2.8973" armature="0.1" damping="0.1" limited="true"/>
            <geom size="0.06 0.0495" pos="0 0 -0.0495" quat="0 1 0 0" type="capsule" contype="2" group="1" rgba="0.92 0.92 0.95 1"/>
            <geom size="0.055 0.04125" pos="0.04125 0 0" quat="0.707107 0 -0.707107 0" type="capsule" contype="2" group="1" rgba="0.92 0.92 0.95 1"/>
            <body name="link4" pos="0.0825 0 0" quat="0.707107 0.707107 0 0">
              <inertial pos="-0.05317 0.104419 0.027454" quat="0.65058 0.529822 -0.0962034 0.535518" mass="3.5879" diaginertia="0.0349596 0.0281483 0.0106201"/>
              <joint name="joint4" range="-3.0718 -0.0698" armature="0.1" damping="0.1" limited="true"/>
              <geom size="0.06 0.06" type="cylinder" contype="2" group="1" rgba="0.25 0.25 0.28 1"/>
              <geom size="0.055 0.0539821" pos="-0.03625 0.071 0" quat="0.707107 0.523957 0.474836 0" type="capsule" contype="2" group="1" rgba="0.92 0.92 0.95 1"/>
              <body name="link5" pos="-0.0825 0.384 0" quat="0.707107 -0.707107 0 0">
                <inertial pos="-0.011953 0.041065 -0.038437" quat="0.987313 -0.0121953 0.0719187 -0.141037" mass="1.22595" diaginertia="0.0367625 0.0288531 0.00803437"/>
                <joint name="joint5" range="-2.8973 2.8973" armature="0.05" damping="0.1" limited="true"/>
                <geom size="0.055 0.095" pos="0 0 -0.138" quat="0 1 0 0" type="capsule" contype="2" group="1" rgba="0.92 0.92 0.95 1"/>
                <geom size="0.03 0.06" pos="0 0.055 -0.113" quat="0 1 0 0" type="capsule" contype="2" group="1" rgba="0.92 0.92 0.95 1"/>
                <body name="link6" quat="0.707107 0.707107 0 0">
                  <inertial pos="0.060149 -0.014117 -0.010517" quat="0.101075 0.59332 0.0287227 0.798079" mass="1.66656" diaginertia="0.00584276 0.00431037 0.00159787"/>
                  <joint name="joint6" range="-0.0175 3.7525" armature="0.05" damping="0.1" limited="true"/>
                  <geom size="0.055 0.055" type="cylinder" contype="2" group="1" rgba="0.25 0.25 0.28 1"/>
                  <geom size="0.045 0.034" pos="0.054 0 0" quat="0.707107 0 -0.707107 0" type="capsule" contype="2" group="1" rgba="0.92 0.92 0.95 1"/>
                  <body name="link7" pos="0.088 0 0" quat="0.707107 0.707107 0 0">
                    <inertial pos="0.010517 -0.004252 0.061597" quat="0.992939 -0.0762041 0.0733595 -0.0537067" mass="0.735522" diaginertia="0.0127345 0.0101055 0.00451803"/>
                    <joint name="joint7" range="-2.8973 2.8973" armature="0.05" damping="0.1" limited="true"/>
                    <geom size="0.045 0.0745" pos="0 0 0.0325" quat="0 1 0 0" type="cylinder" contype="2" group="1" rgba="0.25 0.25 0.28 1"/>
                    <site name="flange" pos="0 0 0.107" group="4"/>
                    <body name="hand" pos="0 0 0.107" quat="0.92388 0 0 -0.382683">
                      <inertial pos="0 0 0.03" mass="0.73" diaginertia="0.00265233 0.000371083 0.00258542"/>
                      <geom size="0.025 0.1 0.0285" pos="0 0 0.03" type="box" contype="2" group="1" rgba="0.92 0.92 0.95 1"/>
                      <site name="tcp" pos="0 0 0.1034" group="4"/>
                      <body name="finger_left" pos="0 0 0.0584">
                        <inertial pos="0 0.01 0.03" mass="0.015" diaginertia="2e-06 2e-06 1e-06"/>
                        <joint name="finger_joint1" type="slide" range="0 0.04" armature="0.05" damping="200" axis="0 1 0" limited="true"/>
                        <geom size="0.011 0.01 0.0275" pos="0 0.01 0.0275" type="box" contype="2" condim="4" group="1" priority="1" friction="1.5 0.01 0.001" solref="0.004" solimp="0.95 0.99" rgba="0.25 0.25 0.28 1"/>
                      </body>
                      <body name="finger_right" pos="0 0 0.0584">
                        <inertial pos="0 -0.01 0.03" mass="0.015" diaginertia="2e-06 2e-06 1e-06"/>
                        <joint name="finger_joint2" type="slide" range="0 0.04" armature="0.05" damping="200" axis="0 -1 0" limited="true"/>
                        <geom size="0.011 0.01 0.0275" pos="0 -0.01 0.0275" type="box" contype="2" condim="4" group="1" priority="1" friction="1.5 0.01 0.001" solref="0.004" solimp="0.95 0.99" rgba="0.25 0.25 0.28 1"/>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <tendon>
    <fixed name="finger_opening" springlength="0">
      <joint joint="finger_joint1" coef="0.5"/>
      <joint joint="finger_joint2" coef="0.5"/>
    </fixed>
  </tendon>

  <equality>
    <joint joint1="finger_joint2" joint2="finger_joint1"/>
  </equality>

  <actuator>
    <general name="torque1" joint="joint1" ctrlrange="-87 87" ctrllimited="true" forcelimited="true" forcerange="-87 87"/>
    <general name="torque2" joint="joint2" ctrlrange="-87 87" ctrllimited="true" forcelimited="true" forcerange="-87 87"/>
    <general name="torque3" joint="joint3" ctrlrange="-87 87" ctrllimited="true" forcelimited="true" forcerange="-87 87"/>
    <general name="torque4" joint="joint4" ctrlrange="-87 87" ctrllimited="true" forcelimited="true" forcerange="-87 87"/>
    <general name="torque5" joint="joint5" ctrlrange="-12 12" ctrllimited="true" forcelimited="true" forcerange="-12 12"/>
    <general name="torque6" joint="joint6" ctrlrange="-12 12" ctrllimited="true" forcelimited="true" forcerange="-12 12"/>
    <general name="torque7" joint="joint7" ctrlrange="-12 12" ctrllimited="true" forcelimited="true" forcerange="-12 12"/>
    <general name="gripper" tendon="finger_opening" ctrlrange="0 0.04" ctrllimited="true" forcelimited="true" forcerange="-140 140" biastype="affine" gainprm="4000" biasprm="0 -4000"/>
  </actuator>

  <keyframe>
    <key name="home" qpos="0 -0.785398 0 -2.35619 0 1.5708 0.785398 0.04 0.04" ctrl="0 0 0 0 0 0 0 0.04"/>
  </keyframe>
</mujoco>
