#pragma once

#include <array>

/// A list of at most N values in place: the firmware's one way of holding a bounded list (statics,
/// spheres, obstacles, peers, constraints). No heap; the size can never leave 0..N, because the
/// only ways to change it (push_back, resize, clear) refuse what does not fit and say so.
/// Indices are int, as every count in the firmware is; an index outside 0..size() - 1 is the
/// caller's error, as for std::array.

namespace cfk {

template <typename T, int N>
class FixedVector {
  static_assert(N >= 1, "a bounded list holds at least one value");

 public:
  [[nodiscard]] int size() const noexcept { return size_; }
  [[nodiscard]] bool empty() const noexcept { return size_ == 0; }
  [[nodiscard]] bool full() const noexcept { return size_ == N; }
  [[nodiscard]] static constexpr int capacity() noexcept { return N; }

  /// Appends `value`; false, and nothing changes, when the list is full.
  [[nodiscard]] bool push_back(const T& value) noexcept {
    if (full()) return false;
    items_[static_cast<unsigned>(size_++)] = value;
    return true;
  }
  /// Appends a value-initialised element and returns it; nullptr, and nothing changes, when full.
  [[nodiscard]] T* append() noexcept {
    if (full()) return nullptr;
    T& slot = items_[static_cast<unsigned>(size_++)];
    slot = T{};
    return &slot;
  }
  /// Sets the size to n (elements beyond the old size keep what they held); false, and nothing
  /// changes, when n is outside 0..N.
  [[nodiscard]] bool resize(int n) noexcept {
    if (n < 0 || n > N) return false;
    size_ = n;
    return true;
  }
  void clear() noexcept { size_ = 0; }

  T& operator[](int i) noexcept { return items_[static_cast<unsigned>(i)]; }
  const T& operator[](int i) const noexcept { return items_[static_cast<unsigned>(i)]; }
  T& back() noexcept { return items_[static_cast<unsigned>(size_ - 1)]; }
  const T& back() const noexcept { return items_[static_cast<unsigned>(size_ - 1)]; }

  T* begin() noexcept { return items_.data(); }
  T* end() noexcept { return items_.data() + size_; }
  const T* begin() const noexcept { return items_.data(); }
  const T* end() const noexcept { return items_.data() + size_; }
  T* data() noexcept { return items_.data(); }
  const T* data() const noexcept { return items_.data(); }

 private:
  std::array<T, N> items_{};
  int size_ = 0;
};

}  // namespace cfk
