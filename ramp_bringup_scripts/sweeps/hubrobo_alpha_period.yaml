# make sweep-demo: where HubRobo stays attached on the rough asteroid, over the distribution
# factor alpha and the leg phase's period, for RAMP (alpha 0.5 is PMD, 1.0 FMD) and ramp_qp.
# Each cell plans one crawl cycle (12.8 s at the scenario's 1.5 s phases) offline and tracks it
# in the simulator: its largest pull on a gripper against the 0.9 N holding force.
base: hubrobo_pmd
mode: offline
methods: [ramp, ramp_qp]
cycles: 1
axes:
  alpha: [0.0, 0.25, 0.5, 0.75, 1.0]
  swing_period: [1.25, 1.5, 2.0]
plot: [alpha, swing_period]
