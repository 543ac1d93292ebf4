// A bump allocator over one caller-provided block of memory, with a sizing mode.
//
// The same sequence of take() calls is run twice: first on a sizing Arena (no memory, it only
// adds up offsets and padding) to learn how many bytes a layout needs, then on an Arena over a
// block of at least that many bytes, aligned to kAlignment, where it hands out the same offsets.
// Offsets are aligned relative to the block's start, so both passes agree exactly whenever the
// block is kAlignment-aligned and no request asks for more than kAlignment.
//
// Nothing here allocates, throws or frees: the Arena never owns its block.
#pragma once

#include <cstddef>
#include <cstdint>

namespace tsr_rt {

class Arena {
 public:
  // The strictest alignment a request may ask for, and the one the block must have.
  static constexpr std::size_t kAlignment = 16;

  // A sizing Arena: take() returns nullptr and only counts.
  Arena() noexcept = default;
  // An Arena over [base, base + capacity). base must be kAlignment-aligned (see aligned()).
  Arena(void* base, std::size_t capacity) noexcept
      : base_(static_cast<unsigned char*>(base)), capacity_(capacity) {}

  static bool aligned(const void* p) noexcept {
    return reinterpret_cast<std::uintptr_t>(p) % kAlignment == 0;
  }

  // Reserve `bytes` at the next multiple of `align` (a power of two <= kAlignment). Returns the
  // address, or nullptr in a sizing Arena or when the block is exhausted (then exhausted()).
  // used() advances either way, so a sizing pass and an exhausted one report the bytes needed.
  void* take(std::size_t bytes, std::size_t align) noexcept {
    const std::size_t start = (used_ + align - 1) & ~(align - 1);
    used_ = start + bytes;
    if (base_ == nullptr) return nullptr;
    if (used_ > capacity_ || align > kAlignment) {
      exhausted_ = true;
      return nullptr;
    }
    return base_ + start;
  }

  // The address the next take() starts from (before its alignment); nullptr when sizing.
  unsigned char* cursor() const noexcept { return base_ == nullptr ? nullptr : base_ + used_; }

  bool sizing() const noexcept { return base_ == nullptr; }
  bool exhausted() const noexcept { return exhausted_; }
  std::size_t used() const noexcept { return used_; }  // bytes from the block's start, padding included

 private:
  unsigned char* base_ = nullptr;
  std::size_t capacity_ = 0;
  std::size_t used_ = 0;
  bool exhausted_ = false;
};

}  // namespace tsr_rt
