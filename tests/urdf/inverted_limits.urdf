<robot name="inv">
  <link name="base"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
  <link name="arm"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
  <joint name="knee" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 1 0"/><limit lower="1" upper="-1" effort="1" velocity="1"/></joint>
</robot>
