model: {lengths: [0.06, 0.06]}
surface: {normal: [1.0e200, 0]}
