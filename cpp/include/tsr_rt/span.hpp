// A fixed-capacity array that lives in memory it does not own (an Arena's block): the
// replacement for the std::vector work buffers of the controller and the QP, which must never
// resize. Its size is set once, when it is laid out; copying a Span copies the view, not the data.
#pragma once

#include <cstddef>
#include <new>
#include <type_traits>

#include "tsr_rt/arena.hpp"

namespace tsr_rt {

template <class T>
class Span {
  // The elements are never destroyed (the block is released as a whole).
  static_assert(std::is_trivially_destructible<T>::value, "Span holds trivially destructible types");
  static_assert(alignof(T) <= Arena::kAlignment, "element alignment above Arena::kAlignment");

 public:
  Span() noexcept = default;

  // Lay out `count` copies of `init` in `arena`. In a sizing Arena (or an exhausted one) the
  // Span stays empty and only the bytes are counted.
  static Span make(Arena& arena, std::size_t count, const T& init) noexcept {
    Span s;
    void* p = arena.take(count * sizeof(T), alignof(T));
    if (p == nullptr) return s;
    s.data_ = static_cast<T*>(p);
    s.size_ = count;
    for (std::size_t i = 0; i < count; ++i) ::new (static_cast<void*>(s.data_ + i)) T(init);
    return s;
  }

  // Point at the same elements of a copy of the block moved by delta bytes (a restored
  // snapshot, snapshot.cpp); an empty Span stays empty.
  void relocate(std::ptrdiff_t delta) noexcept {
    if (data_ != nullptr) data_ = reinterpret_cast<T*>(reinterpret_cast<unsigned char*>(data_) + delta);
  }

  T* data() noexcept { return data_; }
  const T* data() const noexcept { return data_; }
  std::size_t size() const noexcept { return size_; }
  std::size_t bytes() const noexcept { return size_ * sizeof(T); }
  T& operator[](std::size_t i) noexcept { return data_[i]; }
  const T& operator[](std::size_t i) const noexcept { return data_[i]; }
  T* begin() noexcept { return data_; }
  T* end() noexcept { return data_ + size_; }
  const T* begin() const noexcept { return data_; }
  const T* end() const noexcept { return data_ + size_; }

 private:
  T* data_ = nullptr;
  std::size_t size_ = 0;
};

}  // namespace tsr_rt
