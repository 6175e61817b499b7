# The calibrated flow model's fit; written by `make calibration`, do not edit by hand.
model: calibrated (reduced_model/flow/calibrated.py)
form: jet-area ratio = s0 + s_re lg Re + beta (s_slope + s_slope_re lg Re), Re = |Phi|
  / (w nu), beta the throat's convergence slope
fit:
  s0: 0.483393
  s_re: 0.196083
  s_slope: 0.34777
  s_slope_re: -0.18985
reynolds_range:
- 99.99999737519089
- 9999.999802575889
slope_range:
- 0.2
- 0.876768
far_factor: 10.0
residual:
  rms: 0.04419
  max: 0.11499
  points: 40
  leave_one_out_rms: 0.04998
  leave_one_out_max: 0.13769
  rms_without_the_slope_terms: 0.08129
  leave_one_out_rms_without_the_slope_terms: 0.0869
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
  residual: -0.026836
- channel: env_re100_g0.2_l3
  reynolds: 99.999997
  slope: 0.4
  status: steady
  fitted_ratio: 0.868189
  residual: 0.005402
- channel: env_re100_g0.2_l6
  reynolds: 99.999997
  slope: 0.2
  status: steady
  fitted_ratio: 0.873917
  residual: 0.004745
- channel: env_re100_g0.4_l1.5
  reynolds: 99.999997
  slope: 0.876768
  status: steady
  fitted_ratio: 0.837911
  residual: -0.009652
- channel: env_re100_g0.4_l3
  reynolds: 99.999997
  slope: 0.438384
  status: steady
  fitted_ratio: 0.904096
  residual: 0.042535
- channel: env_re100_g0.4_l6
  reynolds: 99.999997
  slope: 0.219192
  status: steady
  fitted_ratio: 0.934923
  residual: 0.066363
- channel: env_re200_g0.2_l1.5
  reynolds: 199.999997
  slope: 0.8
  status: steady
  fitted_ratio: 0.847414
  residual: -0.015907
- channel: env_re200_g0.2_l3
  reynolds: 199.999997
  slope: 0.4
  status: steady
  fitted_ratio: 0.892311
  residual: -0.006642
- channel: env_re200_g0.2_l6
  reynolds: 199.999997
  slope: 0.2
  status: steady
  fitted_ratio: 0.897033
  residual: -0.019737
- channel: env_re200_g0.4_l1.5
  reynolds: 199.999997
  slope: 0.876768
  status: steady
  fitted_ratio: 0.864175
  residual: 0.007693
- channel: env_re200_g0.4_l3
  reynolds: 199.999997
  slope: 0.438384
  status: steady
  fitted_ratio: 0.918911
  residual: 0.023377
- channel: env_re200_g0.4_l6
  reynolds: 199.999997
  slope: 0.219192
  status: steady
  fitted_ratio: 0.952229
  residual: 0.03717
- channel: env_re500_g0.2_l1.5
  reynolds: 499.999984
  slope: 0.8
  status: time_averaged
  fitted_ratio: 0.873489
  residual: -0.007422
- channel: env_re500_g0.2_l3
  reynolds: 499.999984
  slope: 0.4
  status: time_averaged
  fitted_ratio: 0.921813
  residual: -0.02495
- channel: env_re500_g0.2_l6
  reynolds: 499.999984
  slope: 0.2
  status: not_converged
  fitted_ratio: null
  residual: null
- channel: env_re500_g0.4_l1.5
  reynolds: 499.999992
  slope: 0.876768
  status: steady
  fitted_ratio: 0.894232
  residual: 0.025959
- channel: env_re500_g0.4_l3
  reynolds: 499.999992
  slope: 0.438384
  status: steady
  fitted_ratio: 0.942972
  residual: 0.002528
- channel: env_re500_g0.4_l6
  reynolds: 499.999992
  slope: 0.219192
  status: steady
  fitted_ratio: 0.968047
  residual: -0.008482
- channel: env_re1000_g0.2_l1.5
  reynolds: 999.99997
  slope: 0.8
  status: time_averaged
  fitted_ratio: 0.884331
  residual: -0.009886
- channel: env_re1000_g0.2_l3
  reynolds: 999.99997
  slope: 0.4
  status: time_averaged
  fitted_ratio: 0.936862
  residual: -0.046068
- channel: env_re1000_g0.2_l6
  reynolds: 999.99997
  slope: 0.2
  status: time_averaged
  fitted_ratio: 0.951929
  residual: -0.075356
- channel: env_re1000_g0.4_l1.5
  reynolds: 999.999962
  slope: 0.876768
  status: steady
  fitted_ratio: 0.912414
  residual: 0.035223
- channel: env_re1000_g0.4_l3
  reynolds: 999.999962
  slope: 0.438384
  status: steady
  fitted_ratio: 0.95977
  residual: -0.014647
- channel: env_re1000_g0.4_l6
  reynolds: 999.999962
  slope: 0.219192
  status: steady
  fitted_ratio: 0.985517
  residual: -0.037512
- channel: env_re2000_g0.2_l1.5
  reynolds: 1999.999923
  slope: 0.8
  status: steady
  fitted_ratio: 0.902252
  residual: -0.005272
- channel: env_re2000_g0.2_l3
  reynolds: 1999.999923
  slope: 0.4
  status: steady
  fitted_ratio: 0.953616
  residual: -0.06548
- channel: env_re2000_g0.2_l6
  reynolds: 1999.999923
  slope: 0.2
  status: steady
  fitted_ratio: 1.029966
  residual: -0.044916
- channel: env_re2000_g0.4_l1.5
  reynolds: 1999.999923
  slope: 0.876768
  status: steady
  fitted_ratio: 0.924631
  residual: 0.03852
- channel: env_re2000_g0.4_l3
  reynolds: 1999.999923
  slope: 0.438384
  status: steady
  fitted_ratio: 0.970958
  residual: -0.037431
- channel: env_re2000_g0.4_l6
  reynolds: 1999.999923
  slope: 0.219192
  status: steady
  fitted_ratio: 1.086702
  residual: 0.017173
- channel: env_re5000_g0.2_l1.5
  reynolds: 4999.999891
  slope: 0.8
  status: steady
  fitted_ratio: 0.915494
  residual: -0.00962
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
  residual: 0.033056
- channel: env_re5000_g0.4_l1.5
  reynolds: 4999.999891
  slope: 0.876768
  status: steady
  fitted_ratio: 0.938985
  residual: 0.041084
- channel: env_re5000_g0.4_l3
  reynolds: 4999.999891
  slope: 0.438384
  status: steady
  fitted_ratio: 0.993392
  residual: -0.059907
- channel: env_re5000_g0.4_l6
  reynolds: 4999.999891
  slope: 0.219192
  status: steady
  fitted_ratio: 1.203486
  residual: 0.072488
- channel: env_re10000_g0.2_l1.5
  reynolds: 9999.999803
  slope: 0.8
  status: steady
  fitted_ratio: 0.923281
  residual: -0.01514
- channel: env_re10000_g0.2_l3
  reynolds: 9999.999803
  slope: 0.4
  status: steady
  fitted_ratio: 1.01603
  residual: -0.087043
- channel: env_re10000_g0.2_l6
  reynolds: 9999.999803
  slope: 0.2
  status: steady
  fitted_ratio: 1.273541
  residual: 0.088143
- channel: env_re10000_g0.4_l1.5
  reynolds: 9999.999803
  slope: 0.876768
  status: steady
  fitted_ratio: 0.946064
  residual: 0.039244
- channel: env_re10000_g0.4_l3
  reynolds: 9999.999803
  slope: 0.438384
  status: steady
  fitted_ratio: 1.019487
  residual: -0.067786
- channel: env_re10000_g0.4_l6
  reynolds: 9999.999803
  slope: 0.219192
  status: steady
  fitted_ratio: 1.292485
  residual: 0.114987
