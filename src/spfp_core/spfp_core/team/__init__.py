"""The team protocol, ROS-free (docs/architecture.md).

One `MemberSession` per robot holds the protocol between the robot's controller and its teammates: the
versioned constraint agreement and the same-step switch, lockstep waiting, realtime extrapolation of a
teammate's path state, teammate and plant loss and return, the degraded and start-up laws. It takes decoded
inputs with the simulated stamp they carry and a monotonic time `now` passed in (it never reads a clock), and
answers with what to send (`Outbox`). `PlantSession` is the plant simulator's side of the loop. The rclpy
nodes are adapters of both; `TeamSimulator` wires them in one process through an in-memory transport
(`transport.py`) whose delay, loss, stall, kill and reordering models are seeded, in simulated time.
"""
