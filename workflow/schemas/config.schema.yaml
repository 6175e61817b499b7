$schema: "https://json-schema.org/draft/2020-12/schema"
description: >
  Settings of the CFD verification pipeline (config/config.yaml). Every default is stated here,
  once: the workflow fills missing keys from these defaults (snakemake.utils.validate with
  set_default), and pipeline.settings builds the mesh and solver settings from the same defaults.
type: object
additionalProperties: false
properties:
  aims:
    description: >
      the verdict's aims (results/verify/verdict.md): per use of the reduced model, the error
      it may have (percent; the separation point in minimum gaps) and what the use is called
    type: object
    additionalProperties: false
    default:
      flow_rate: {limit: 10, meaning: Flow rate}
      wall_pressure: {limit: 10, meaning: Wall pressure up to separation}
      separation: {limit: 0.5, meaning: Separation point}
      velum_response: {limit: 10, meaning: Velum response}
    properties:
      flow_rate: {$ref: "#/$defs/aim"}
      wall_pressure: {$ref: "#/$defs/aim"}
      separation: {$ref: "#/$defs/aim"}
      velum_response: {$ref: "#/$defs/aim"}
  verdict_groups:
    description: the verdict's groups of channels, each summarised on its own (fnmatch patterns)
    type: array
    items:
      type: object
      additionalProperties: false
      required: [name, channels]
      properties:
        name: {type: string}
        channels: {type: array, minItems: 1, items: {type: string}}
    default: []
  verdict_with:
    description: >
      studies the verdict also reads (and so runs): convergence (three-grid uncertainty),
      model_form (the two references' spread), crosscode (the two CFD codes' difference on
      the laminar channels), three_d (the 3D runs' difference from 2D), coupled (the
      collapse effort), envelope
    type: array
    items: {enum: [convergence, model_form, crosscode, three_d, coupled, envelope]}
    uniqueItems: true
    default: []
  threads_per_case:
    description: threads of one OpenFOAM run (decomposePar + mpirun when > 1)
    type: integer
    minimum: 1
    maximum: 64
    default: 1
  verify_level: {enum: [small, medium, fine], default: medium}
  model_form_level:
    description: >
      level of the second (transient laminar) reference of `snakemake model_form` and of the
      primary runs it is set beside: a transient run costs about 8 times more per level
      (4 times the cells, half the time step), so small by default (docs/theory/cfd.md)
    enum: [small, medium, fine]
    default: small
  model_form_transient:
    description: >
      transient settings of the second reference (results/cfd/NAME/LEVEL/laminar/) over the
      transient section's (its keys and ranges): its average is continued up to 48
      flow-through times, the primary references' fallback up to the transient section's 24.
      The 2.5 ms baseline shape's laminar flow wanders with a period of about 20 flow-through
      times: its halves are 1.2 % apart on 24, 0.76 % on 48 (docs/theory/cfd.md). Its runs are
      pressure-driven, where PISO (1 outer corrector) has no wall-cell artefact: 3 outer
      passes moved the 17.5 ms shape's mean flow by 0.09 % (its halves are 0.6 % apart) at
      twice the run time, 1,211 s instead of 564 s (docs/theory/cfd.md)
    type: object
    default: {max_average_flow_throughs: 48.0, outer_correctors: 1}
  bfs_channels:
    description: laminar backward-facing steps against Erturk (2008), `snakemake bfs`
    type: array
    items: {type: string}
    default: [bfs_re100, bfs_re200, bfs_re300, bfs_re400]
  bfs_level:
    description: the level of the OpenFOAM runs of `bfs_channels`
    enum: [small, medium, fine]
    default: medium
  bfs_fe_channels:
    description: >
      the steps the finite-element Newton code runs at all three levels in `snakemake bfs`
      (its three-level study of each; Erturk 2008 reports steady solutions to Re 3000)
    type: array
    items: {type: string}
    default: [bfs_re100, bfs_re200, bfs_re300, bfs_re400, bfs_re500, bfs_re600, bfs_re800]
  crosscode_channels:
    description: >
      the laminar channels `snakemake crosscode` runs through both CFD codes at all three
      levels (results/crosscode/errors.*); ring_tT are the in-vitro ring's shapes
    type: array
    items: {type: string}
    default: [poiseuille, cosine_bump_re100, cosine_bump_re300, ring_t0.0625, ring_t0.1250]
  crosscode_levels:
    description: the levels the cross-code table compares at
    type: array
    items: {enum: [small, medium, fine]}
    default: [medium, fine]
  three_d_channels:
    description: >
      the channels `snakemake three_d` runs in 3D (results/three_d/NAME/LEVEL/): the
      baseline's shapes, a cosine bump, Poiseuille's slot; any cases/channels/ file is a 3D
      target of its own
    type: array
    items: {type: string}
    default: [poiseuille, cosine_bump_re100, baseline_t0.0025, baseline_t0.0075,
              baseline_t0.0125, baseline_t0.0175, baseline_t0.0200]
  three_d_levels:
    description: >
      the levels `snakemake three_d` runs them at (medium and fine are cluster runs:
      --profile profiles/slurm)
    type: array
    minItems: 1
    items: {enum: [small, medium, fine]}
    default: [small]
  three_d_duct_levels:
    description: the levels of the developed duct's study against the series
    type: array
    minItems: 1
    items: {enum: [small, medium, fine]}
    default: [small, medium, fine]
  verify_channels:
    description: channels of `snakemake verify`, files in cases/channels/ by name
    type: array
    items: {type: string}
    default: [poiseuille, cosine_bump_re100, cosine_bump_re300, cosine_bump_re2000]
  convergence_channels:
    description: channels of `snakemake convergence`, at small, medium and fine
    type: array
    minItems: 1
    items: {type: string}
    default: [baseline_t0.0025, baseline_t0.0075, baseline_t0.0175, baseline_t0.0200,
              cosine_bump_re100]
  baseline:
    description: the paper's baseline run by the reduced solver; its shapes become channels
    type: object
    additionalProperties: false
    default: {}
    properties:
      case: {type: string, default: cases/paper/baseline.yaml}
      duration_s: {type: number, exclusiveMinimum: 0, default: 0.02}
      shape_interval_s: {type: number, exclusiveMinimum: 0, default: 0.0025}
      shape_times_s:
        type: array
        items: {type: number, exclusiveMinimum: 0}
        default: [0.0025, 0.0075, 0.0125, 0.0175, 0.02]
  invitro:
    description: >-
      the in-vitro set-up's latex ring run by the reduced solver (its production defaults);
      its shapes at shape_times_s become channels ring_tT of the verification set (none by
      default; config/config.yaml names two)
    type: object
    additionalProperties: false
    default: {}
    properties:
      case: {type: string, default: cases/invitro/latex_cylinder.yaml}
      duration_s: {type: number, exclusiveMinimum: 0, default: 0.125}
      shape_interval_s: {type: number, exclusiveMinimum: 0, default: 0.0625}
      shape_times_s:
        type: array
        items: {type: number, exclusiveMinimum: 0}
        default: []
      mesh:
        description: >-
          mesh settings of the ring's channels over the mesh section's (keys and ranges of the
          mesh section): its throat is a hundredth of its inlet, so its upstream cells follow
          the local gap (docs/theory/cfd.md)
        type: object
        default: {upstream_cap_min_gaps: null}
  coupled:
    description: >-
      the static collapse of `snakemake coupled`: the case's velum in equilibrium under its
      CFD-computed load (a partitioned fixed point, pipeline/coupled.py) and under each
      reduced flow model's, at each imposed pressure drop
    type: object
    additionalProperties: false
    default: {}
    properties:
      case: {type: string, default: cases/paper/baseline.yaml}
      overrides:
        description: case overrides (KEY=VALUE); by default 30x the paper's E, not saturated
        type: array
        items: {type: string}
        default: ["velum.youngs_modulus_pa=3e5"]
      dp_pa:
        description: imposed pressure drops (total pressure at the inlet over the outlet), Pa
        type: array
        minItems: 1
        items: {type: number, exclusiveMinimum: 0, maximum: 10000}
        default: [50, 100, 200, 300, 400, 500, 600]
      level: {type: string, enum: [small, medium, fine], default: small}
      max_iterations:
        description: fixed-point iterations (CFD runs) per point before it stops unconverged
        type: integer
        minimum: 1
        maximum: 100
        default: 15
      tolerance_fraction:
        description: converged when the face moves less than this fraction of the minimum gap
        type: number
        exclusiveMinimum: 0
        maximum: 0.5
        default: 0.01
  study:
    description: >-
      the sampled study `snakemake study` runs as chunks of runs (one Snakemake job each,
      through a cluster profile when one machine is not enough) and merges into one table
    type: object
    additionalProperties: false
    default: {}
    properties:
      file: {type: string, default: cases/paper/study_1000.yaml}
      chunks: {type: integer, minimum: 1, maximum: 100000, default: 8}
  sensitivity:
    description: >-
      the global sensitivity study `snakemake sensitivity` runs as chunks (one process each;
      through a cluster profile for larger n) and merges with its Sobol' indices
    type: object
    additionalProperties: false
    default: {}
    properties:
      file: {type: string, default: cases/paper/sensitivity.yaml}
      chunks: {type: integer, minimum: 1, maximum: 100000, default: 2}
  calibration:
    description: >-
      the envelope-style cosine bumps (same height as the envelope's) whose CFD the calibrated
      flow model is fitted to (snakemake calibration), at a level
    type: object
    additionalProperties: false
    default: {}
    properties:
      level: {type: string, enum: [small, medium, fine], default: small}
      reynolds:
        type: array
        minItems: 2
        items: {type: number, exclusiveMinimum: 0}
        default: [100, 200, 500, 1000, 2000, 5000, 10000]
      gap_ratio:
        type: array
        minItems: 1
        items: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
        default: [0.2, 0.4]
      length_ratio:
        type: array
        minItems: 1
        items: {type: number, exclusiveMinimum: 0}
        default: [1.5, 3.0, 6.0]
  envelope:
    description: cosine-bump constrictions of a channel of height H over Re = q/nu, h0/H, L/H
    type: object
    additionalProperties: false
    default: {}
    properties:
      height_m: {type: number, exclusiveMinimum: 0, default: 0.01}
      reynolds:
        type: array
        minItems: 1
        items: {type: number, exclusiveMinimum: 0}
        default: [100, 500, 2000]
      gap_ratio:
        type: array
        minItems: 1
        items: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
        default: [0.2, 0.4]
      length_ratio:
        type: array
        minItems: 1
        items: {type: number, exclusiveMinimum: 0}
        default: [1.5, 3.0]
  three_d:
    description: >
      the channels in three dimensions (pipeline/three_d): the structured 2D mesh of the mesh
      section extruded over the depth in layers graded toward the side wall, at level small
      (each finer level splits every layer in two)
    type: object
    additionalProperties: false
    default: {}
    properties:
      half_depth:
        description: >
          mesh half the slot, from the side wall to a symmetry plane at mid-depth (the flow of
          a steady run is symmetric there); false: the full depth, a side wall at both ends
        type: boolean
        default: true
      side_first_cell_fraction:
        description: >
          height of the cells at the side wall over the channel's minimum gap at level small
          (halved per level): twice the 2D walls' fraction (mesh.first_cell_fraction, y+ max
          0.6-0.8 at small on the baseline shapes), so about 1.5 at small and below 1 from
          level medium on
        type: number
        exclusiveMinimum: 0
        maximum: 0.25
        default: 0.006
      side_max_growth:
        description: >
          largest ratio of neighbouring layer thicknesses at level small (its square root at
          medium, 1.18, its fourth root at fine); the layers from the side wall to the core
          are most of a 3D mesh's cells, and 1.4 at small takes 39 % fewer than 1.2
        type: number
        exclusiveMinimum: 1
        maximum: 2
        default: 1.4
      depth_cell_max_gaps:
        description: >
          thickest layer at level small, in minimum gaps: past the side wall's boundary layer
          (a gap or so thick) the flow varies slowly across the depth
        type: number
        exclusiveMinimum: 0
        default: 2.0
      initialise_from_2d:
        description: >
          start a 3D run from the 2D run of the same channel and level (its solution on each
          column of the extruded mesh, the velocity damped toward the side wall by the laminar
          duct's slowest mode, pipeline/three_d/initial.py) instead of a uniform field; the
          converged answer does not depend on it, the iteration count does
        type: boolean
        default: true
      non_orthogonal_correctors:
        description: >
          SIMPLE's pressure correctors past the first in a 3D run (the 2D runs take 1): the
          converged answer does not depend on them (the non-orthogonal correction is explicit in
          the converged flux either way), the cost of an iteration does
        type: integer
        minimum: 0
        maximum: 3
        default: 0
      max_iterations:
        description: >
          the iterations a steady 3D run may take before it is judged (solver.max_iterations
          in 2D); a run whose residuals have not reached the solver section's bounds by then is
          not_converged, reported and never used
        type: integer
        minimum: 10
        default: 2000
  mesh_by_channel:
    description: >
      per channel (its name), mesh settings over the mesh section's (its keys and ranges), for
      both CFD codes and every rule that meshes it: e.g. a longer outlet extension where a
      channel's recirculation would otherwise reach the outlet (docs/theory/cfd.md)
    type: object
    additionalProperties: {type: object}
    default: {}
  mesh:
    description: >
      sizes at level small; each finer level halves them all (pipeline/mesh.py). Structured
      meshes (pipeline/blocks.py) use structured, first_cell_fraction, max_growth,
      cells_along_gap and the end sizes; the unstructured fallback the other keys.
    type: object
    additionalProperties: false
    default: {}
    properties:
      structured:
        description: mapped (transfinite) quadrilaterals where the walls can be blocked
        type: boolean
        default: true
      first_cell_fraction:
        description: >
          height of the wall cells over the local gap at level small (halved per level).
          Measured on the baseline shapes (kOmegaSST, low-Re wall treatment): 0.003 gives
          y+ max 0.6-0.8 at small (reported per run; 0.02 gave about 5); the runs stop on
          their settled outputs and mass conservation (solver.stop_tolerance,
          solver.continuity_tolerance), not on the pressure residual, which stalls near 5e-3
          on these meshes (docs/theory/cfd.md)
        type: number
        exclusiveMinimum: 0
        maximum: 0.25
        default: 0.003
      max_growth:
        description: largest ratio of neighbouring cell heights across the channel at level small
        type: number
        exclusiveMinimum: 1
        maximum: 2
        default: 1.15
      max_growth_along:
        description: >
          largest ratio of neighbouring cell lengths along the channel at level small (its
          square root at medium): where the sizes wanted at two cuts are out of reach of each
          other (past the in-vitro ring's separated zone, where the gap opens by two orders of
          magnitude within a few millimetres), the larger one is lowered to what cells growing
          by this ratio reach (pipeline.blocks.graded_sizes); 1.35 lies above the largest ratio
          of every other channel's mesh (the cosine bumps' inlet extensions), which it leaves
          as it was
        type: number
        exclusiveMinimum: 1
        maximum: 2
        default: 1.35
      cells_along_gap:
        description: >
          cells along the channel per local gap (at most twice the minimum gap) at the cuts
          inside the domain (channel inlet and outlet, throat, steps)
        type: number
        exclusiveMinimum: 0
        default: 8.0
      upstream_cap_min_gaps:
        description: >
          at the cuts upstream of the throat (the channel's inlet) the along-channel size is
          the local gap over cells_along_gap, the gap taken at most this many minimum gaps;
          null: the local gap itself (the flow there accelerates on the local gap's scale).
          2 holds the meshes every gated reference and the calibrated flow model were made
          on; the in-vitro ring, whose throat is a hundredth of its inlet, sets null
          (invitro.mesh)
        type: [number, "null"]
        exclusiveMinimum: 0
        default: 2.0
      inlet_end_size_gaps:
        description: cell length at the start of the inlet extension, in inlet gaps
        type: number
        exclusiveMinimum: 0
        default: 0.5
      outlet_end_size_gaps:
        description: >
          cell length at the end of the outlet extension (and at any cut past the separated
          zone), in local gaps
        type: number
        exclusiveMinimum: 0
        default: 1.0
      separated_zone_gaps:
        description: >
          the fine cells along the channel reach this many minimum gaps past the throat (the
          jet, its separation and reattachment: a laminar step at Re 400 reattaches 8.2 step
          heights downstream, Erturk 2008), then grow to the outlet
        type: number
        exclusiveMinimum: 0
        default: 10.0
      max_memory_mb:
        description: >
          the memory a channel's run may use (MB); the mesh rule refuses, before gmsh, a mesh
          whose run would need more (pipeline.mesh.check_memory: its cell count times 2 kB a
          cell). null: this machine's physical memory
        type: [number, "null"]
        exclusiveMinimum: 0
        default: null
      inlet_extension_heights:
        description: straight inlet, in inlet heights
        type: number
        minimum: 0
        default: 2.0
      outlet_extension_heights:
        description: straight outlet, in outlet heights (the jet)
        type: number
        minimum: 0
        default: 8.0
      cells_across_throat:
        description: minimum gap / cell size at the throat
        type: number
        exclusiveMinimum: 1
        default: 10.0
      cells_across_inlet:
        description: inlet height / cell size far from walls and throat
        type: number
        exclusiveMinimum: 1
        default: 12.0
      wall_refinement:
        description: cells at the walls are this much smaller
        type: number
        minimum: 1
        default: 2.5
      throat_zone_gaps:
        description: throat sizes hold within this many gaps of it
        type: number
        exclusiveMinimum: 0
        default: 4.0
  solver:
    description: simpleFoam settings and the convergence verdict (pipeline/foam/)
    type: object
    additionalProperties: false
    default: {}
    properties:
      laminar_max_reynolds:
        description: >
          model auto: laminar up to this Re = q/nu (the channel's own definition, mean velocity
          times height over nu), kOmegaSST above. 1000 lies below the Reynolds number at which
          turbulence can sustain itself in a plane channel (Re = 2q/nu of about 1300-2000:
          Patel & Head 1969, J. Fluid Mech. 38:181; q/nu of about 650-1000), so every run
          below it is laminar; where steady laminar does not converge the run is transient
          laminar and time-averaged (transient). Above it the flow is transitional and
          kOmegaSST is the primary reference, transient laminar the second (docs/theory/cfd.md)
        type: number
        exclusiveMinimum: 0
        default: 1000.0
      max_iterations: {type: integer, minimum: 10, default: 5000}
      stop_tolerance:
        description: >
          a steady run stops itself when its free output (inlet pressure at a given flow,
          flow at a given pressure drop) differs from its running average over stop_window
          iterations by at most this fraction of its expected size, and the initial residuals
          of U, k and omega are below a tenth of the judgement bounds (OpenFOAM's
          runTimeControl); measured: a baseline shape then stops at 700 of 5000 iterations
          with its flow rate within 2e-6 of the 5000-iteration one
        type: number
        exclusiveMinimum: 0
        default: 1.0e-5
      stop_window: {type: integer, minimum: 10, default: 100}
      initialise_from_coarser:
        description: >
          start a medium or fine run from the next coarser level's solution of the same
          channel and reference (OpenFOAM's mapFields, -consistent) instead of a uniform
          field; the converged answer does not depend on it, the iteration count does
        type: boolean
        default: true
      residual_p:
        description: converged = last initial residuals at most these and the outputs stable
        type: number
        exclusiveMinimum: 0
        default: 1.0e-3
      residual_u: {type: number, exclusiveMinimum: 0, default: 1.0e-3}
      residual_turbulence:
        description: k and omega plateau near 1e-4-1e-3 with wall functions while the outputs no longer move
        type: number
        exclusiveMinimum: 0
        default: 2.0e-3
      stability_tolerance:
        description: relative change of the monitored output allowed over the last stability_window
        type: number
        exclusiveMinimum: 0
        default: 2.0e-3
      stability_window: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.1}
      continuity_tolerance:
        description: >
          mass conservation that stands in for the pressure residual: simpleFoam's continuity
          error over the throat's rate U0/h0 (pipeline/foam/judge.py). Measured at level
          small: 1e-8 to 4e-5 on the verify channels once their outputs had stopped moving,
          while the normalised p residual of the curved-wall ones stalled at 1e-3 to 9e-3
        type: number
        exclusiveMinimum: 0
        default: 1.0e-4
      turbulence_intensity:
        description: inlet turbulence intensity of kOmegaSST runs
        type: number
        exclusiveMinimum: 0
        maximum: 1
        default: 0.05
  transient:
    description: >
      transient laminar runs (pimpleFoam: PIMPLE outer passes, or PISO), time-averaged
      (pipeline/foam/). Times are in flow-through times of the channel, T = channel length /
      mean inlet velocity
    type: object
    additionalProperties: false
    default: {}
    properties:
      max_courant: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.8}
      startup_flow_throughs:
        description: the start-up transient left out of the average
        type: number
        exclusiveMinimum: 0
        default: 2.0
      average_flow_throughs:
        description: the averaging window after the start-up
        type: number
        exclusiveMinimum: 0
        default: 6.0
      max_average_flow_throughs:
        description: >
          a run whose average has not settled (settle_tolerance) is continued with its window
          doubled (6, 12, 24 flow-through times by default) while the doubled window stays
          within this; a window that never settles leaves the run not_converged
        type: number
        exclusiveMinimum: 0
        default: 24.0
      settle_tolerance:
        description: >
          the average has settled when the means of the window's two halves differ by at
          most this fraction (of the mean flow rate; of the pressure drop for the inlet
          pressure); otherwise the run is not_converged
        type: number
        exclusiveMinimum: 0
        default: 0.01
      outer_correctors:
        description: >
          PIMPLE outer correctors per time step (1: PISO; more: SIMPLEC-consistent outer
          passes). On wall-resolved cells one PISO pass does not couple pressure and
          velocity in the throat's wall cells (their diffusion number far above 1), and a
          prescribed-flow run's mean is biased; 3 passes remove it
          (benchmarks/piso_wall_cells.py measures both; docs/theory/cfd.md: known limits of
          the reference)
        type: integer
        minimum: 1
        maximum: 20
        default: 3
  gci:
    description: grid uncertainty (Celik et al. 2008, pipeline/uncertainty.py)
    type: object
    additionalProperties: false
    default: {}
    properties:
      safety_factor:
        description: Fs of the three-grid GCI with an observed order (Celik et al. 2008, 1.25)
        type: number
        minimum: 1
        default: 1.25
      fallback_safety_factor:
        description: Fs without an observed order (oscillatory or divergent), on the difference of the two finest grids (Roache 1998, 3)
        type: number
        minimum: 1
        default: 3.0
$defs:
  aim:
    type: object
    additionalProperties: false
    required: [limit, meaning]
    properties:
      limit: {type: number, exclusiveMinimum: 0}
      meaning: {type: string}
