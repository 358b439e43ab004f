timing:
  dt: 0.002
  t_contact: 0.4
  t_switch: 0.3
  t_final: 0.5
  substeps: 4
free_phase:
  mode: ddp
  r: 1e-3
  max_iterations: 20
