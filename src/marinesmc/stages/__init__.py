"""Loop stages: each module holds one stage's scenario section (its pydantic spec), the step that compiles
that section for a vehicle into arrays, and the ``@njit`` kernels the closed loop calls.

reference, paths, waves, disturbance, thrusters, faults, avoidance (artificial potential field) and guidance
(line-of-sight path following). SI units, radians; NED earth frame, body frame x forward, y starboard, z down.
"""
