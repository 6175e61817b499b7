"""Every default of the production model, stated once.

Case files (:mod:`reduced_model.case`), the coupled model's parameters, the flow theory's keyword
defaults and the default velum all read their defaults from here; the CFD pipeline's comparison
reads the flow theory's options through :func:`reduced_model.production_flow_options`, so what
it judges is what ``reduced-model run`` uses.
"""

#: E of the velum: "a 10 kPa value was taken for the Young modulus" (seed paper, sec. 3).
YOUNGS_MODULUS_PA = 10e3
#: "a value close to 0.5 was chosen for the Poisson ratio" (seed paper, sec. 3).
POISSON_RATIO = 0.49
#: The velum's material: ``linear`` (small strain, the seed paper's assumption) or
#: ``neo_hookean`` (finite strain, nearly incompressible; reduced_model.fem.hyperelastic).
MATERIAL = "linear"
#: Soft tissue, mostly water.
TISSUE_DENSITY_KG_M3 = 1000.0
#: Rayleigh damping ratio at DAMPING_FREQUENCIES_HZ, spanning the velum's lowest modes (3-31 Hz
#: for the 30 x 5 mm body). Soft-tissue loss factors of 0.1-0.3 are usual at these frequencies
#: (Fung, Biomechanics, 1993, ch. 7).
DAMPING_RATIO = 0.1
DAMPING_FREQUENCIES_HZ = (2.0, 40.0)
#: FE element size; the baseline's outputs change < 0.1 % from 1.25 to 0.6 mm
#: (docs/theory/model.md).
MESH_SIZE_M = 1.0e-3
#: Pressure on the velum's non-airway faces (docs/theory/model.md).
OTHER_FACES_PRESSURE = "upstream"
#: Whether the airway face carries the flow's pressure past the separation point (p2 there,
#: against the other faces' pressure) or only up to it. The seed paper integrates its eq. 4
#: "up to the flow separation point" (sec. 4), where eq. 4 holds; past it its flow has p = p2
#: ("the pressure recovery past the flow separation point is so small that it can in general
#: be neglected"), which the face there still feels, as the CFD's wall pressure shows
#: (docs/theory/model.md, "Why the paper says hypopnea").
LOAD_PAST_SEPARATION = True
#: Initial minimum gap of the default outline (docs/theory/model.md).
MIN_GAP_M = 5e-3
#: Frontal width over which pressure forces are integrated: "a 30-mm value" (seed paper, sec. 3).
DEPTH_M = 0.030
#: Air at room temperature.
AIR_DENSITY_KG_M3 = 1.2
AIR_KINEMATIC_VISCOSITY_M2_S = 1.5e-5
#: The flow theory of every run unless a case names another (reduced_model/flow/): the seed
#: paper's eqs. 3-4.
FLOW_MODEL = "paper"
#: Separation "at the point where the area reaches 1.2 times the minimum area" (seed, sec. 4).
SEPARATION_RATIO = 1.2
#: Thwaites' laminar separation criterion lambda = theta^2 U'/nu = -0.09 (Thwaites 1949; White,
#: Viscous Fluid Flow, 2006, sec. 4-6.6), of the boundary_layer flow model.
THWAITES_SEPARATION = -0.09
#: Drive dp(t) = pmax sin(2 pi f t): the seed's pmax sin(4 pi t) with pmax = 800 Pa over its
#: half period (sec. 5).
PMAX_PA = 800.0
FREQUENCY_HZ = 2.0
DURATION_S = 0.25
#: Time integration: local error tolerance, absolute displacement floor, spectral radius.
RTOL = 1e-3
ATOL_M = 1e-6
RHO_INF = 0.5
#: The velum's model in time: ``craig_bampton`` (reduced_model.reduction: the face's unknowns
#: plus the interior's fixed-interface modes up to REDUCTION_CUTOFF_HZ) or ``none`` (the full
#: FE model). docs/theory/reduced-order.md has the accuracy and the speed of each.
REDUCTION = "craig_bampton"
REDUCTION_CUTOFF_HZ = 300.0
#: Steps (accepted and rejected) after which a run stops with status "stopped": the baseline
#: takes about 550, an undamped one (damping_ratio 0) 4,600, the slowest of 1,000 random valid
#: cases (benchmarks/stress_reduced.py) a few thousand; at 3-12 ms a step this bounds a run
#: to a few minutes.
MAX_STEPS = 20_000
#: Limits of the resource estimate made before a run: FE triangles (the baseline has about
#: 600; 8.4k unknowns cost 13 ms a step) and output times (each writes a VTU and a channel).
MAX_ELEMENTS = 40_000
MAX_OUTPUTS = 2_000

#: Interval of the exported shapes, VTU files and snapshots.
SHAPE_INTERVAL_S = 0.025
