# The calibrated flow model's fit; written by `make calibration`, do not edit by hand.
model: calibrated (reduced_model/flow/calibrated.py)
form: jet-area ratio = s0 + s_re lg Re + beta (s_slope + s_slope_re lg Re), Re = |Phi|
  / (w nu), beta the throat's convergence slope
fit:
  s0: 0.472347
  s_re: 0.198496
  s_slope: 0.363214
  s_slope_re: -0.193199
reynolds_range:
- 99.99999737519089
- 9999.999802575889
slope_range:
- 0.2
- 0.876768
far_factor: 10.0
residual:
  rms: 0.0443
  max: 0.11593
  points: 41
  leave_one_out_rms: 0.05005
  leave_one_out_max: 0.13876
  rms_without_the_slope_terms: 0.08023
  leave_one_out_rms_without_the_slope_terms: 0.08575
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
  residual: -0.027613
- channel: env_re100_g0.2_l3
  reynolds: 99.999997
  slope: 0.4
  status: steady
  fitted_ratio: 0.868189
  residual: 0.008123
- channel: env_re100_g0.2_l6
  reynolds: 99.999997
  slope: 0.2
  status: steady
  fitted_ratio: 0.873917
  residual: 0.009214
- channel: env_re100_g0.4_l1.5
  reynolds: 99.999997
  slope: 0.876768
  status: steady
  fitted_ratio: 0.837911
  residual: -0.011101
- channel: env_re100_g0.4_l3
  reynolds: 99.999997
  slope: 0.438384
  status: steady
  fitted_ratio: 0.904096
  residual: 0.04492
- channel: env_re100_g0.4_l6
  reynolds: 99.999997
  slope: 0.219192
  status: steady
  fitted_ratio: 0.934923
  residual: 0.070665
- channel: env_re200_g0.2_l1.5
  reynolds: 199.999997
  slope: 0.8
  status: steady
  fitted_ratio: 0.847414
  residual: -0.016605
- channel: env_re200_g0.2_l3
  reynolds: 199.999997
  slope: 0.4
  status: steady
  fitted_ratio: 0.892311
  residual: -0.004245
- channel: env_re200_g0.2_l6
  reynolds: 199.999997
  slope: 0.2
  status: steady
  fitted_ratio: 0.897033
  residual: -0.015792
- channel: env_re200_g0.4_l1.5
  reynolds: 199.999997
  slope: 0.876768
  status: steady
  fitted_ratio: 0.864175
  residual: 0.006401
- channel: env_re200_g0.4_l3
  reynolds: 199.999997
  slope: 0.438384
  status: steady
  fitted_ratio: 0.918911
  residual: 0.025478
- channel: env_re200_g0.4_l6
  reynolds: 199.999997
  slope: 0.219192
  status: steady
  fitted_ratio: 0.952229
  residual: 0.040966
- channel: env_re500_g0.2_l1.5
  reynolds: 499.999984
  slope: 0.8
  status: time_averaged
  fitted_ratio: 0.873516
  residual: -0.007986
- channel: env_re500_g0.2_l3
  reynolds: 499.999984
  slope: 0.4
  status: time_averaged
  fitted_ratio: 0.921839
  residual: -0.022953
- channel: env_re500_g0.2_l6
  reynolds: 499.999984
  slope: 0.2
  status: time_averaged
  fitted_ratio: 0.928752
  residual: -0.047685
- channel: env_re500_g0.4_l1.5
  reynolds: 499.999992
  slope: 0.876768
  status: steady
  fitted_ratio: 0.894232
  residual: 0.024876
- channel: env_re500_g0.4_l3
  reynolds: 499.999992
  slope: 0.438384
  status: steady
  fitted_ratio: 0.942972
  residual: 0.004252
- channel: env_re500_g0.4_l6
  reynolds: 499.999992
  slope: 0.219192
  status: steady
  fitted_ratio: 0.968047
  residual: -0.005354
- channel: env_re1000_g0.2_l1.5
  reynolds: 999.99997
  slope: 0.8
  status: time_averaged
  fitted_ratio: 0.887018
  residual: -0.007711
- channel: env_re1000_g0.2_l3
  reynolds: 999.99997
  slope: 0.4
  status: time_averaged
  fitted_ratio: 0.936959
  residual: -0.044323
- channel: env_re1000_g0.2_l6
  reynolds: 999.99997
  slope: 0.2
  status: time_averaged
  fitted_ratio: 0.951933
  residual: -0.072625
- channel: env_re1000_g0.4_l1.5
  reynolds: 999.999962
  slope: 0.876768
  status: steady
  fitted_ratio: 0.912414
  residual: 0.034297
- channel: env_re1000_g0.4_l3
  reynolds: 999.999962
  slope: 0.438384
  status: steady
  fitted_ratio: 0.95977
  residual: -0.013207
- channel: env_re1000_g0.4_l6
  reynolds: 999.999962
  slope: 0.219192
  status: steady
  fitted_ratio: 0.985517
  residual: -0.034889
- channel: env_re2000_g0.2_l1.5
  reynolds: 1999.999923
  slope: 0.8
  status: steady
  fitted_ratio: 0.902252
  residual: -0.005704
- channel: env_re2000_g0.2_l3
  reynolds: 1999.999923
  slope: 0.4
  status: steady
  fitted_ratio: 0.953616
  residual: -0.064156
- channel: env_re2000_g0.2_l6
  reynolds: 1999.999923
  slope: 0.2
  status: steady
  fitted_ratio: 1.029966
  residual: -0.042715
- channel: env_re2000_g0.4_l1.5
  reynolds: 1999.999923
  slope: 0.876768
  status: steady
  fitted_ratio: 0.924631
  residual: 0.037752
- channel: env_re2000_g0.4_l3
  reynolds: 1999.999923
  slope: 0.438384
  status: steady
  fitted_ratio: 0.970958
  residual: -0.036276
- channel: env_re2000_g0.4_l6
  reynolds: 1999.999923
  slope: 0.219192
  status: steady
  fitted_ratio: 1.086702
  residual: 0.01929
- channel: env_re5000_g0.2_l1.5
  reynolds: 4999.999891
  slope: 0.8
  status: steady
  fitted_ratio: 0.915494
  residual: -0.009945
- channel: env_re5000_g0.2_l3
  reynolds: 4999.999891
  slope: 0.4
  status: not_converged
  fitted_ratio: null
  residual: null
- channel: env_re5000_g0.2_l6
  reynolds: 4999.999891
  slope: 0.2
  status: steady
  fitted_ratio: 1.170857
  residual: 0.034563
- channel: env_re5000_g0.4_l1.5
  reynolds: 4999.999891
  slope: 0.876768
  status: steady
  fitted_ratio: 0.938985
  residual: 0.040524
- channel: env_re5000_g0.4_l3
  reynolds: 4999.999891
  slope: 0.438384
  status: steady
  fitted_ratio: 0.993392
  residual: -0.059127
- channel: env_re5000_g0.4_l6
  reynolds: 4999.999891
  slope: 0.219192
  status: steady
  fitted_ratio: 1.203486
  residual: 0.073937
- channel: env_re10000_g0.2_l1.5
  reynolds: 9999.999803
  slope: 0.8
  status: steady
  fitted_ratio: 0.923281
  residual: -0.015385
- channel: env_re10000_g0.2_l3
  reynolds: 9999.999803
  slope: 0.4
  status: steady
  fitted_ratio: 1.01603
  residual: -0.086469
- channel: env_re10000_g0.2_l6
  reynolds: 9999.999803
  slope: 0.2
  status: steady
  fitted_ratio: 1.273541
  residual: 0.089126
- channel: env_re10000_g0.4_l1.5
  reynolds: 9999.999803
  slope: 0.876768
  status: steady
  fitted_ratio: 0.946064
  residual: 0.038842
- channel: env_re10000_g0.4_l3
  reynolds: 9999.999803
  slope: 0.438384
  status: steady
  fitted_ratio: 1.019487
  residual: -0.067291
- channel: env_re10000_g0.4_l6
  reynolds: 9999.999803
  slope: 0.219192
  status: steady
  fitted_ratio: 1.292485
  residual: 0.115931
