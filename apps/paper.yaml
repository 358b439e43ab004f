# The paper's tapping task (Li & Valero-Cuevas, section IV), made exact by docs/reference_problem.md.
# Every key, its unit and its default: `finger_lq --schema` (and README.md).
# This file ships the force reference lambda_ref = 0.1 that Fig. 4 needs: with the cost of
# eq. 54 exactly as printed nothing holds lambda at 0.1 (see paper_as_printed.yaml).
model:
  preset: paper                 # l = (0.06, 0.06, 0.05) m, m = (0.05, 0.05, 0.03) kg, no gravity
surface:
  normal: [1, 0]                # the line x = 0 (eq. 52); Phi = p_x, free side x < 0
  offset: 0.0                   # m
  contact: bilateral            # the paper's rigid, bilateral constraint
  restitution: 0.0              # plastic impact
start:
  theta_deg: [78.41, 28.04, 28.09]   # at rest, fingertip 4.0 cm from the surface at contact height
timing:
  dt: 0.001                     # s: controller period (N = 500 free steps)
  t_contact: 0.5                # s: the fingertip reaches the surface
  t_switch: 0.35                # s: switch to the contact controller, before contact
  t_final: 0.6                  # s
  substeps: 10                  # RK4 substeps per controller period
free_phase:
  mode: robust
  r: 1.0e-4                     # eq. 53
  qf: 1.0
  max_iterations: 200
  # Not in the paper: eq. 53's optimum swings ~2.3 mm through the surface at 0.29-0.47 s and would
  # touch it before the switch; the plan keeps 0.5 mm clear until the last 0.15 s, as the constraint
  # Phi + margin <= 0 (augmented Lagrangian, to 1e-8 m; `clearance_method: penalty` is the one-sided
  # penalty of weight clearance_weight instead, which passes the margin by ~0.6 um).
  clearance_weight: 1.0e3       # 1/(s m^2); 0 = eq. 53 alone (with the constraint: only > 0 counts)
  clearance_margin: 0.0005      # m
  clearance_ramp: 0.15          # s
  clearance_method: augmented_lagrangian
  clearance_tolerance: 1.0e-8   # m
contact_phase:
  theta0_deg: [60, 30, 36.86989764584401]  # acos(-0.6) - 90 deg: on the surface; the paper prints 37 (0.09 mm off)
  lambda0: 0.1                  # N
  lambda_ref: 0.1               # N: the force reference (not in the printed eq. 54)
  r1: 1.0e-3                    # eq. 54
  r2: 1.0e-4                    # eq. 54
  qf: 1.0
  horizon: switch_to_end
  torque_reference: zero        # eq. 54 weights tau itself (the default, equilibrium, weights tau - u0)
design:
  weights: finger_scaled        # the paper's numbers: every scale ratio is 1 for the paper's finger
  discretisation: euler         # eq. 20: A = I + dt F_x (the default, zoh, is exact for any finger)
