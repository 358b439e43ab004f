// run_task's stages for n = Dynamic: the one place they are instantiated for this size.
#include "run_task_fixed.hpp"

namespace finger_lq {
template TaskResult detail::run_task_fixed<Dynamic>(const TaskConfig&, const TaskProgress&);
}  // namespace finger_lq
