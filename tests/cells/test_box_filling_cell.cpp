// tests/cells/test_box_filling_cell.cpp — the box-filling cell's transitions with synthetic inputs (issue 18 §3).
#include <gtest/gtest.h>

#include <chrono>

#include "box_filling_rig.hpp"

namespace cellmate::cells {
namespace {

using testing::Rig;

TEST(BoxFillingCell, Debug) {
  const auto t0 = std::chrono::steady_clock::now();
  Rig rig;
  rig.run_until_event("placed", 40.0);
  std::printf("%s", rig.event_log().c_str());
  std::printf("t=%.2f phase=%s state=%s wall=%.2fs allocs=%ld\n", rig.time(), rig.phase().c_str(),
              rig.task_state().c_str(), std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(),
              rig.step_allocations);
}

}  // namespace
}  // namespace cellmate::cells
