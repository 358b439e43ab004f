surface:
  normal: [1, 0.2]
  offset: 0.001
  shift: -0.002
  contact: unilateral
  restitution: 0.3
