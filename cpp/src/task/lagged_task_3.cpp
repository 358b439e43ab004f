// run_task's stages with the actuator lag for n = 3: the one place they are instantiated for this size.
#include "lagged_task_stages.hpp"

namespace finger_lq::detail {
template void run_lagged_task<3>(const TaskSetting<3>&, StageReporter&, TaskResult&);
}  // namespace finger_lq::detail
