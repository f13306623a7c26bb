# dual_arm_bl: the baseline spline swing, no momentum distribution.
# The paper's experiment: the dual-arm air-floating robot, planar, its fixed limb bolted to the
# plate with the F/T sensor; a single step of the swing limb, 0.15 m stride, 0.07 m height, 2 s.
scenario: dual_arm_bl
robot: dual_arm
method: bl
alpha: 0.0
timeout_s: 6.0
planner:
  gait: single_step
  stride: 0.15
  step_height: 0.07
  swing_period: 2.0
sim:
  real_time_factor: 1.0  # like hardware: flat out, the streams outrun the Python planner
  gravity: 0.0
