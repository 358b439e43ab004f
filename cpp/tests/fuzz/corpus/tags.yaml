timing: {t_switch: !!str 0.3}
surface: !custom {offset: 0}
