"""The README's Python example (python/tests/test_readme_examples.py runs it and keeps the two equal)."""
import finger_lq as fl

# The paper's tapping task: the contact design, the free-phase iLQR and the simulation.
result = fl.run_task(fl.TaskConfig.paper())
sim = result.summary["simulation"]
print(f"contact at {sim['contact_time_s']:.4f} s, lambda {sim['final_lambda_N']:.4f} N at 0.6 s")

# Your own finger: change the task and run it again.
task = fl.TaskConfig.paper()
task.t_switch = 0.45  # switch to the contact controller 50 ms before the planned contact
late = fl.run_task(task)
print(f"switch at 450 ms: contact at {late.summary['simulation']['contact_time_s']:.4f} s, ok = {late.ok}")
