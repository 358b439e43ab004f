model:
  preset: uniform
  n: 4
contact_phase:
  theta0_deg: [50, 30, 20, 10]
start:
  theta_deg: [20, 10, 5, 5]
