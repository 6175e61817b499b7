# Backward-facing step, Re = 800 (Erturk 2008, Computers & Fluids 37:633)
name: bfs_re800
description: laminar backward-facing step, expansion ratio 2 (inlet height = step
  height S = H/2 = 5 mm), 22 H of channel after the step (the pipeline's 8 H outlet
  extension puts the outlet 30 H downstream), Re = U H / nu = 800 with U the mean
  inlet velocity
lower:
- [0.0, 0.005]
- [0.0, 0.0]
- [0.22, 0.0]
upper:
- [0.0, 0.01]
- [0.22, 0.01]
depth_m: 0.03
fluid: {density_kg_m3: 1.2, kinematic_viscosity_m2_s: 1.5e-05}
inlet_profile: parabolic
flow_rate_m3s: 0.00018
model: laminar
