# Why the paper says hypopnea and we say apnea: the baseline's verdict over the
# assumptions the seed paper leaves open. At the paper's E = 10 kPa, 5 mm gap, pmax 800 Pa:
# - the pressure on the velum's other faces: the upstream one (ours) or the downstream one;
# - the face loaded past the separation point (ours) or only up to it ("integrating the
#   pressure along the x axis up to the flow separation point", sec. 4);
# - the outline: where its closest point to the wall lies (throat at 30, 60 (ours) or 90 % of
#   the length) and how much the face converges towards it (2 or 6 (ours) mm more gap at the
#   attachment);
# - the attachment: the root edge only (ours), or the top face's first 30 % of the length too;
# - the damping ratio: 0.02, 0.1 (ours), 0.3.
name: assumptions_sweep
base: baseline.yaml
vary:
  velum.other_faces_pressure: [upstream, downstream]
  velum.load_past_separation: [true, false]
  velum.geometry.throat_fraction: [0.3, 0.6, 0.9]
  velum.geometry.root_extra_gap_m: [0.002, 0.006]
  velum.geometry.attached_top_fraction: [0.0, 0.3]
  velum.damping_ratio: [0.02, 0.1, 0.3]
