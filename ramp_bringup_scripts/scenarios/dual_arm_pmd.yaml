# dual_arm_pmd: LRST with partial momentum distribution (alpha 0.5).
# The paper's experiment: the dual-arm air-floating robot, planar, its fixed limb bolted to the
# plate with the F/T sensor; a single step of the swing limb, 0.15 m stride, 0.07 m height, 2 s.
scenario: dual_arm_pmd
robot: dual_arm
method: ramp
alpha: 0.5
timeout_s: 6.0
planner:
  gait: single_step
  stride: 0.15
  step_height: 0.07
  swing_period: 2.0
sim:
  real_time_factor: 1.0  # like hardware: flat out, the streams outrun the Python planner
  gravity: 0.0
