"""A hand-checkable model: a sacrum welded to ground and one vertebra above it on a
flexion-extension joint, with one vertical muscle posterior to the joint."""

from __future__ import annotations

MASS_KG = 2.0
COM_M = (0.02, 0.1, 0.0)  # vertebra CoM relative to the joint centre
MUSCLE_X_M = -0.05  # the muscle runs vertically 5 cm posterior to the joint centre
GRAVITY = 9.80665


def two_vertebrae_osim_text() -> str:
    inertia = "0.001 0.001 0.001 0 0 0"
    return f"""<?xml version="1.0" encoding="UTF-8" ?>
<OpenSimDocument Version="40000"><Model name="two_vertebrae">
<gravity>0 -{GRAVITY} 0</gravity>
<BodySet name="bodyset"><objects>
<Body name="sacrum"><mass>5</mass><mass_center>0 -0.05 0</mass_center><inertia>{inertia}</inertia></Body>
<Body name="lumbar1"><mass>{MASS_KG}</mass><mass_center>{COM_M[0]} {COM_M[1]} {COM_M[2]}</mass_center><inertia>{inertia}</inertia></Body>
</objects></BodySet>
<JointSet name="jointset"><objects>
<WeldJoint name="base"><socket_parent_frame>/ground</socket_parent_frame><socket_child_frame>/bodyset/sacrum</socket_child_frame></WeldJoint>
<CustomJoint name="L1_S1_IVDjnt"><socket_parent_frame>/bodyset/sacrum</socket_parent_frame><socket_child_frame>/bodyset/lumbar1</socket_child_frame>
<coordinates><Coordinate name="L1_S1_FE"><range>-1 1</range></Coordinate></coordinates>
<SpatialTransform>
<TransformAxis name="rotation1"><coordinates>L1_S1_FE</coordinates><axis>0 0 1</axis><LinearFunction name="function"><coefficients>1 0</coefficients></LinearFunction></TransformAxis>
<TransformAxis name="rotation2"><coordinates></coordinates><axis>1 0 0</axis><Constant name="function"><value>0</value></Constant></TransformAxis>
<TransformAxis name="rotation3"><coordinates></coordinates><axis>0 1 0</axis><Constant name="function"><value>0</value></Constant></TransformAxis>
<TransformAxis name="translation1"><coordinates></coordinates><axis>1 0 0</axis><Constant name="function"><value>0</value></Constant></TransformAxis>
<TransformAxis name="translation2"><coordinates></coordinates><axis>0 1 0</axis><Constant name="function"><value>0</value></Constant></TransformAxis>
<TransformAxis name="translation3"><coordinates></coordinates><axis>0 0 1</axis><Constant name="function"><value>0</value></Constant></TransformAxis>
</SpatialTransform></CustomJoint>
</objects></JointSet>
<ForceSet name="forceset"><objects>
<Thelen2003Muscle name="erector"><max_isometric_force>1000</max_isometric_force><optimal_fiber_length>0.08</optimal_fiber_length><tendon_slack_length>0.02</tendon_slack_length><pennation_angle_at_optimal>0</pennation_angle_at_optimal>
<GeometryPath name="path"><PathPointSet><objects>
<PathPoint name="origin"><socket_parent_frame>/bodyset/sacrum</socket_parent_frame><location>{MUSCLE_X_M} -0.05 0</location></PathPoint>
<PathPoint name="insertion"><socket_parent_frame>/bodyset/lumbar1</socket_parent_frame><location>{MUSCLE_X_M} 0.05 0</location></PathPoint>
</objects></PathPointSet></GeometryPath></Thelen2003Muscle>
</objects></ForceSet>
</Model></OpenSimDocument>
"""
