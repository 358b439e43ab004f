# The paper's tapping task (Li & Valero-Cuevas, section IV; shared spec problem.md).
model:
  preset: paper          # l = (0.06, 0.06, 0.05) m, m = (0.05, 0.05, 0.03) kg point masses, no gravity
contact:
  theta0_deg: [60, 30, 36.8699]   # constrained equilibrium [deg]; the paper prints 37 (0.09 mm off the surface)
