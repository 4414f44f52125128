// tests/app/counting_cell.hpp — a cell wrapper that counts heap allocations inside step() only (perceive() and
// start() are outside the real-time rules). Needs tests/support/alloc_counter.cpp in the binary.
#pragma once

#include <vector>

#include "../support/alloc_counter.hpp"
#include "cellmate/hal/cell_interface.hpp"

namespace cellmate::test {

class CountingCell final : public hal::Cell {
 public:
  explicit CountingCell(hal::Cell& inner) : inner_(inner) {}
  void start(const hal::CellInputs& in, hal::CellOutputs& out) override { inner_.start(in, out); }
  void step(const hal::CellInputs& in, hal::CellOutputs& out) noexcept override {
    const long before = allocation_count();
    inner_.step(in, out);
    const long n = allocation_count() - before;
    if (n > 0 && first_alloc_t < 0) first_alloc_t = in.time_s;
    step_allocations += n;
    ++steps;
  }
  void perceive(const hal::CellInputs& in, hal::CellOutputs& out) override {
    const long before = allocation_count();
    inner_.perceive(in, out);
    perceive_allocations += allocation_count() - before;
    ++perceives;
  }
  std::vector<Metric> metrics() const override { return inner_.metrics(); }
  bool done() const noexcept override { return inner_.done(); }

  long step_allocations = 0, steps = 0, perceives = 0;
  long perceive_allocations = 0;  ///< allowed; counted to show the counter sees the cell's allocating work
  double first_alloc_t = -1;

 private:
  hal::Cell& inner_;
};

}  // namespace cellmate::test
