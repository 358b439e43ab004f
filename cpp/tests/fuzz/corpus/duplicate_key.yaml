timing: {t_switch: 0.3, t_switch: 0.2}
