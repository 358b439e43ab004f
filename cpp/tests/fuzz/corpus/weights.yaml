contact_phase: {qf: 1.0e300, r2: 1.0e-300}
model: {com_offsets: [0, 0, 0]}
