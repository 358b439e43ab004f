// run_task's stages with the actuator lag for n = at run time: the one place they are instantiated for this size.
#include "lagged_task_stages.hpp"

namespace finger_lq::detail {
template void run_lagged_task<Dynamic>(const TaskSetting<Dynamic>&, StageReporter&, TaskResult&);
}  // namespace finger_lq::detail
