# A thousand baselines sampled over the four parameters a modelling team varies first: the
# velum's stiffness and compressibility, the constriction's size and the breathing effort.
# Latin hypercube (scipy.stats.qmc), fixed seed: the same command gives the same 1000 runs and,
# rerun, resumes where it stopped.
#   reduced-model sweep cases/paper/study_1000.yaml --out results/study_1000 --jobs 2
name: study_1000
base: baseline.yaml
sample:
  method: latin_hypercube
  n: 1000
  seed: 12
  ranges:
    # 3 kPa (softer than the paper's 10 kPa) to 1 MPa (the stiffness sweep's upper range)
    velum.youngs_modulus_pa: {low: 3.0e3, high: 1.0e6, scale: log}
    # the constriction sweep's 2-20 mm
    airway.min_gap_m: {low: 0.002, high: 0.02, scale: log}
    # quiet breathing (100 Pa) to strong efforts (2 kPa) around the paper's 800 Pa
    drive.pmax_pa: {low: 100.0, high: 2000.0, scale: log}
    # "close to 0.5" (seed, sec. 3): from 0.45 to 0.499
    velum.poisson_ratio: {low: 0.45, high: 0.499}
