// One heap block aligned for an Arena: what the C++ constructors that own their memory
// (Controller(cfg), DenseQp(n_max, m_max)) lay themselves out in. Allocates once, in the
// constructor (throws std::bad_alloc), and frees in the destructor; movable, not copyable.
// Hosted builds only (TSR_RT_EXCEPTIONS): a flight build lays everything out in its own buffer.
//
// operator new[] aligns to __STDCPP_DEFAULT_NEW_ALIGNMENT__, which is 8 on 32-bit ARM and 16
// on x86-64 and aarch64: the block asks for kAlignment - 1 bytes more and starts at the first
// Arena::kAlignment boundary inside, so the Arena's promise holds on every target.
#pragma once

#include "tsr_rt/config.hpp"

#if TSR_RT_EXCEPTIONS
#include <cstddef>
#include <cstdint>
#include <memory>

#include "tsr_rt/arena.hpp"

namespace tsr_rt {

class HeapBlock {
  static constexpr std::size_t kSlack = Arena::kAlignment - 1;  // any start reaches a boundary

 public:
  HeapBlock() noexcept = default;
  explicit HeapBlock(std::size_t bytes) : mem_(new unsigned char[bytes + kSlack]), bytes_(bytes) {
    const std::uintptr_t p = reinterpret_cast<std::uintptr_t>(mem_.get());
    offset_ = static_cast<std::size_t>((Arena::kAlignment - p % Arena::kAlignment) % Arena::kAlignment);
  }

  Arena arena() noexcept { return Arena(mem_.get() + offset_, bytes_); }
  std::size_t bytes() const noexcept { return bytes_; }

 private:
  std::unique_ptr<unsigned char[]> mem_;
  std::size_t bytes_ = 0;
  std::size_t offset_ = 0;
};

}  // namespace tsr_rt
#endif
