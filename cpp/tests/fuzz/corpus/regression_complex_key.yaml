model:
  preset: uniform
  n: 1
contact_phase:
  theta0_deg: [50, 30, 20, 10]
start:
? theta_deg: [20,1e-6, 1e-7, 1e-8]
  g 10, 5, 5]
