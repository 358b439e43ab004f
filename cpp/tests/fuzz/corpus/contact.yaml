contact_phase:
  lambda_ref: null
  horizon: paper_window
  project_theta0: true
