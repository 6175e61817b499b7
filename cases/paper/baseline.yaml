# The seed paper's case (Payan, Pelorson & Perrier, secs. 3-5): E = 10 kPa, nu close to 0.5,
# 30 mm frontal width, dp = 800 Pa sin(4 pi t) over the half period 0-0.25 s.
# The paper gives no coordinates nor gap: the outline is the default one
# (reduced_model.bodies.velum) and the initial minimum gap our choice (README, "The paper's baseline").
name: paper-baseline
velum:
  youngs_modulus_pa: 10000.0
  poisson_ratio: 0.49
  density_kg_m3: 1000.0
  other_faces_pressure: upstream
airway:
  min_gap_m: 0.005
  depth_m: 0.030
flow:
  separation_ratio: 1.2
drive:
  pmax_pa: 800.0
  frequency_hz: 2.0
  duration_s: 0.25
