// A warm iLQR re-solve of a long chain (n = 12, a 24-dimensional state) makes no heap allocation
// either: the fixed-size workspace does not fall back to the heap as sizes grow. Its own file so that
// it compiles beside test_no_malloc_ilqr.cpp (n = 3, 6).
#include "support/resolve_check.hpp"

using finger_lq::IlqrMode;
using finger_lq::test::check_resolve_allocates_nothing;

TEST_CASE("WarmResolveOfALongChainMakesNoHeapAllocation") {
  check_resolve_allocates_nothing<12>(IlqrMode::Robust, false);
}
