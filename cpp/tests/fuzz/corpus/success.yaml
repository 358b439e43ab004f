success: {lambda_tolerance: 0.001, posture_tolerance_deg: 0.01}
