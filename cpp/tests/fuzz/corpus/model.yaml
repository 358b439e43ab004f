model:
  lengths: [0.05, 0.03, 0.02]
  masses: [0.02, 0.01, 0.005]
  com_offsets: [0.02, 0.015, 0.01]
  inertias: [1e-6, 1e-7, 1e-8]
  gravity: [0, -9.81]
