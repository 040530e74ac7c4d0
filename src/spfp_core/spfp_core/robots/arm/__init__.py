"""The serial manipulator: its model read from the URDF (`model`), transverse feedback linearization
(`control`), the disturbance observer, the plant's integrator (`plant`) and its C fast path
(`serial_chain`, `_serial_aba.c`)."""
