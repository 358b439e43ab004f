// run_task's stages for n = 3: the one place they are instantiated for this size.
#include "run_task_fixed.hpp"

namespace finger_lq {
template TaskResult detail::run_task_fixed<3>(const TaskConfig&, const TaskProgress&);
}  // namespace finger_lq
