timing: {t_switch: 0.3}
timing: {t_final: 0.7}
