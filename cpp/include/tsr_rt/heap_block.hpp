// One heap block aligned for an Arena: what the C++ constructors that own their memory
// (Controller(cfg), DenseQp(n_max, m_max)) lay themselves out in. Allocates once, in the
// constructor (throws std::bad_alloc), and frees in the destructor; movable, not copyable.
#pragma once

#include <cstddef>
#include <memory>

#include "tsr_rt/arena.hpp"

namespace tsr_rt {

class HeapBlock {
  static_assert(alignof(std::max_align_t) >= Arena::kAlignment, "operator new[] alignment too small");

 public:
  HeapBlock() noexcept = default;
  explicit HeapBlock(std::size_t bytes)
      : mem_(new std::max_align_t[(bytes + sizeof(std::max_align_t) - 1) / sizeof(std::max_align_t)]),
        bytes_(bytes) {}

  Arena arena() noexcept { return Arena(mem_.get(), bytes_); }
  std::size_t bytes() const noexcept { return bytes_; }

 private:
  std::unique_ptr<std::max_align_t[]> mem_;
  std::size_t bytes_ = 0;
};

}  // namespace tsr_rt
