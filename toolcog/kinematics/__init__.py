"""toolcog.kinematics: robot models (Pinocchio + Coal), IK, manipulability, tool extension.

Modules: ``poses`` (SE2/SE3), ``robot_model`` (load URDF robots), ``robot_config``
(robots from ``config/robots/*.yaml``, base pose applied), ``kinematics`` (FK,
Jacobians, limits), ``planar_ik`` (closed-form, vectorised planar3), ``ik`` (DLS IK),
``collision`` (Coal queries), ``tool_extension`` (paper eq. 20).
"""
