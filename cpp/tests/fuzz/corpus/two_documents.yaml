timing: {t_switch: 0.3}
---
timing: {t_switch: 0.2}
