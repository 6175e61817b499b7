# The calibrated flow model's fit; written by `make calibration`, do not edit by hand.
model: calibrated (reduced_model/flow/calibrated.py)
form: jet-area ratio = s_inf + c / sqrt(Re) + d beta, Re = |Phi| / (w nu), beta the
  throat's convergence slope
fit:
  s_inf: 1.043377
  c: -1.263377
  d: -0.113542
reynolds_range:
- 99.99999737519089
- 9999.999802575889
slope_range:
- 0.2
- 0.876768
far_factor: 10.0
residual:
  rms: 0.0196
  max: 0.03852
  points: 28
  rms_without_the_slope_term: 0.03188
source:
  command: make calibration (snakemake calibration)
  cfd_level: small
  written: '2026-12-15'
  channels: envelope cosine bumps (pipeline/envelope.py), config key 'calibration'
data:
- channel: env_re100_g0.2_l1.5
  reynolds: 99.999997
  slope: 0.8
  status: steady
  fitted_ratio: 0.823179
  residual: -0.003027
- channel: env_re100_g0.2_l3
  reynolds: 99.999997
  slope: 0.4
  status: steady
  fitted_ratio: 0.868189
  residual: -0.003434
- channel: env_re100_g0.4_l1.5
  reynolds: 99.999997
  slope: 0.876768
  status: steady
  fitted_ratio: 0.837911
  residual: 0.020421
- channel: env_re100_g0.4_l3
  reynolds: 99.999997
  slope: 0.438384
  status: steady
  fitted_ratio: 0.904096
  residual: 0.036831
- channel: env_re200_g0.2_l1.5
  reynolds: 199.999997
  slope: 0.8
  status: steady
  fitted_ratio: 0.847414
  residual: -0.015796
- channel: env_re200_g0.2_l3
  reynolds: 199.999997
  slope: 0.4
  status: steady
  fitted_ratio: 0.892311
  residual: -0.016315
- channel: env_re200_g0.2_l6
  reynolds: 199.999997
  slope: 0.2
  status: steady
  fitted_ratio: 0.897033
  residual: -0.034302
- channel: env_re200_g0.4_l1.5
  reynolds: 199.999997
  slope: 0.876768
  status: steady
  fitted_ratio: 0.864175
  residual: 0.009682
- channel: env_re200_g0.4_l3
  reynolds: 199.999997
  slope: 0.438384
  status: steady
  fitted_ratio: 0.918911
  residual: 0.014643
- channel: env_re500_g0.2_l1.5
  reynolds: 499.999984
  slope: 0.8
  status: time_averaged
  fitted_ratio: 0.873489
  residual: -0.022555
- channel: env_re500_g0.2_l3
  reynolds: 499.999984
  slope: 0.4
  status: time_averaged
  fitted_ratio: 0.921813
  residual: -0.019648
- channel: env_re500_g0.4_l1.5
  reynolds: 499.999992
  slope: 0.876768
  status: steady
  fitted_ratio: 0.894232
  residual: 0.006904
- channel: env_re500_g0.4_l3
  reynolds: 499.999992
  slope: 0.438384
  status: steady
  fitted_ratio: 0.942972
  residual: 0.005869
- channel: env_re1000_g0.2_l1.5
  reynolds: 999.99997
  slope: 0.8
  status: time_averaged
  fitted_ratio: 0.884331
  residual: -0.028261
- channel: env_re1000_g0.2_l3
  reynolds: 999.99997
  slope: 0.4
  status: time_averaged
  fitted_ratio: 0.936862
  residual: -0.021148
- channel: env_re1000_g0.4_l1.5
  reynolds: 999.999962
  slope: 0.876768
  status: steady
  fitted_ratio: 0.912414
  residual: 0.008538
- channel: env_re1000_g0.4_l3
  reynolds: 999.999962
  slope: 0.438384
  status: steady
  fitted_ratio: 0.95977
  residual: 0.006118
- channel: env_re2000_g0.2_l1.5
  reynolds: 1999.999923
  slope: 0.8
  status: steady
  fitted_ratio: 0.902252
  residual: -0.022043
- channel: env_re2000_g0.2_l3
  reynolds: 1999.999923
  slope: 0.4
  status: steady
  fitted_ratio: 0.953616
  residual: -0.016095
- channel: env_re2000_g0.4_l1.5
  reynolds: 1999.999923
  slope: 0.876768
  status: steady
  fitted_ratio: 0.924631
  residual: 0.009053
- channel: env_re2000_g0.4_l3
  reynolds: 1999.999923
  slope: 0.438384
  status: steady
  fitted_ratio: 0.970958
  residual: 0.005606
- channel: env_re5000_g0.2_l1.5
  reynolds: 4999.999891
  slope: 0.8
  status: steady
  fitted_ratio: 0.915494
  residual: -0.019183
- channel: env_re5000_g0.2_l3
  reynolds: 4999.999891
  slope: 0.4
  status: not_converged
  fitted_ratio: null
  residual: null
- channel: env_re5000_g0.4_l1.5
  reynolds: 4999.999891
  slope: 0.876768
  status: steady
  fitted_ratio: 0.938985
  residual: 0.013025
- channel: env_re5000_g0.4_l3
  reynolds: 4999.999891
  slope: 0.438384
  status: steady
  fitted_ratio: 0.993392
  residual: 0.017657
- channel: env_re10000_g0.2_l1.5
  reynolds: 9999.999803
  slope: 0.8
  status: steady
  fitted_ratio: 0.923281
  residual: -0.01663
- channel: env_re10000_g0.2_l3
  reynolds: 9999.999803
  slope: 0.4
  status: steady
  fitted_ratio: 1.01603
  residual: 0.030703
- channel: env_re10000_g0.4_l1.5
  reynolds: 9999.999803
  slope: 0.876768
  status: steady
  fitted_ratio: 0.946064
  residual: 0.014871
- channel: env_re10000_g0.4_l3
  reynolds: 9999.999803
  slope: 0.438384
  status: steady
  fitted_ratio: 1.019487
  residual: 0.038518
