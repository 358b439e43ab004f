model: {preset: uniform, n: 40}
timing: {t_final: 100, dt: 0.0001}
free_phase: {max_iterations: 100000000}
