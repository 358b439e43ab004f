start: {theta_deg: [1, 2, 3], thetadot_deg_s: [0, 0, .nan]}
