# A velum outline of one's own: traced from a midsagittal image, in metres, counter-clockwise
# (the airway below the body). Run it with
#   .venv/bin/reduced-model outline cases/examples/custom_outline/case.yaml --out outline.png
#   .venv/bin/reduced-model run cases/examples/custom_outline/case.yaml --out results/custom
name: custom-velum
velum:
  outline: velum.csv        # 43 points x_m, y_m; edge i runs from point i to point i+1
  # The root edge (point 42 back to point 0) is the attachment to the hard palate.
  attached_edges: [42]
  # The lower face from the root (edges 0-17) and the tip's lower half (18-20), down to the
  # tip's most downstream point: consecutive, upstream to downstream.
  airway_edges: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20]
airway:
  min_gap_m: 0.004          # the outline is shifted across the airway to this gap
