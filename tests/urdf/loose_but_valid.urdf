<robot name="loose">
  <!-- No <inertial> on the base, a revolute joint with no <limit>, an axis that is not unit,
       a texture with no file name, a mesh behind package://, a continuous joint. -->
  <link name="base">
    <visual><geometry><mesh filename="package://nowhere/base.dae"/></geometry>
      <material name="m"><texture/></material></visual>
  </link>
  <link name="arm"><inertial><origin xyz="0 0 -0.5" rpy="0.3 0 0"/><mass value="2"/>
    <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.04"/></inertial></link>
  <link name="wheel"><inertial><mass value="0.5"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.002"/></inertial></link>
  <link name="tool"/>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 2 0"/></joint>
  <joint name="spin" type="continuous"><origin xyz="0 0 -1"/><parent link="arm"/><child link="wheel"/><axis xyz="0 0 1"/>
    <limit effort="3" velocity="4"/></joint>
  <joint name="tool_mount" type="fixed"><origin xyz="0.1 0 0"/><parent link="wheel"/><child link="tool"/></joint>
</robot>
