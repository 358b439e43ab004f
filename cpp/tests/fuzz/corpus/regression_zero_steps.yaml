timing:
  dt: 1
  t_contact: 1.0e-9
  t_switch: 0
  t_final: 2.0e-9
