"""The 4-joint manipulator of spfp: its URDF lives in share/spfp_manipulator/urdf/."""
