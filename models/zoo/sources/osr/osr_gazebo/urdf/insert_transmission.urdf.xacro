<?xml version="1.0"?>
<robot xmlns:xacro="http://www.ros.org/wiki/xacro">
    <xacro:macro name="insert_effort_transmission" params="name">
        <transmission name="${name}_tran">
            <type>transmission_interface/SimpleTransmission</type>
            <joint name="${name}">
                <hardwareInterface>EffortJointInterface</hardwareInterface>  <!-- Updated for ROS2 -->
                <mechanicalReduction>1</mechanicalReduction>
            </joint>

            <actuator name="${name}_motor">
                <hardwareInterface>EffortJointInterface</hardwareInterface>  <!-- Updated for ROS2 -->
                <mechanicalReduction>1</mechanicalReduction>
            </actuator>
        </transmission>
    </xacro:macro>

    <xacro:macro name="insert_position_transmission" params="name">
        <transmission name="${name}_tran">
            <type>transmission_interface/SimpleTransmission</type>
            <joint name="${name}">
                <hardwareInterface>PositionJointInterface</hardwareInterface>  <!-- Updated for ROS2 -->
                <mechanicalReduction>1</mechanicalReduction>
            </joint>

            <actuator name="${name}_motor">
                <hardwareInterface>PositionJointInterface</hardwareInterface>  <!-- Updated for ROS2 -->
                <mechanicalReduction>1</mechanicalReduction>
            </actuator>
        </transmission>
    </xacro:macro>

    <xacro:macro name="insert_velocity_transmission" params="name">
        <transmission name="${name}_tran">
            <type>transmission_interface/SimpleTransmission</type>
            <joint name="${name}">
                <hardwareInterface>VelocityJointInterface</hardwareInterface>  <!-- Updated for ROS2 -->
                <mechanicalReduction>1</mechanicalReduction>
            </joint>

            <actuator name="${name}_motor">
                <hardwareInterface>VelocityJointInterface</hardwareInterface>  <!-- Updated for ROS2 -->
                <mechanicalReduction>1</mechanicalReduction>
            </actuator>
        </transmission>
    </xacro:macro>
</robot>
