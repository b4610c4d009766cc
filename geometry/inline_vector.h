#pragma once
// A vector that keeps up to N elements inline (no allocation) and moves to the heap beyond: the
// edge lists of geometry/arc_polygon.h, which a clip builds and drops 24 times per spot evaluation
// (allocation was a third of a thick-mask diagnosis' time, measured with perf). The inline storage
// is left uninitialised and a copy copies the elements in use only. T must be trivially copyable.
#include <cstddef>
#include <new>
#include <type_traits>
#include <vector>

namespace quadsun {

template <class T, size_t N>
class InlineVector {
  static_assert(std::is_trivially_copyable_v<T> && std::is_trivially_destructible_v<T>);

 public:
  InlineVector() {}
  InlineVector(const InlineVector& o) { *this = o; }
  InlineVector& operator=(const InlineVector& o) {
    if (this == &o) return *this;
    n_ = o.n_;
    heap_ = o.heap_;
    if (heap_.empty())
      for (size_t i = 0; i < n_; ++i) new (&s_.v[i]) T(o.s_.v[i]);
    return *this;
  }
  size_t size() const { return heap_.empty() ? n_ : heap_.size(); }
  bool empty() const { return size() == 0; }
  void push_back(const T& v) {
    if (heap_.empty() && n_ < N) {
      new (&s_.v[n_++]) T(v);
      return;
    }
    if (heap_.empty()) heap_.assign(s_.v, s_.v + n_);
    heap_.push_back(v);
  }
  void clear() {
    n_ = 0;
    heap_.clear();
  }
  T& operator[](size_t i) { return heap_.empty() ? s_.v[i] : heap_[i]; }
  const T& operator[](size_t i) const { return heap_.empty() ? s_.v[i] : heap_[i]; }
  T* begin() { return heap_.empty() ? s_.v : heap_.data(); }
  T* end() { return begin() + size(); }
  const T* begin() const { return heap_.empty() ? s_.v : heap_.data(); }
  const T* end() const { return begin() + size(); }

 private:
  union Storage {
    Storage() {}  // uninitialised: elements are constructed as they are pushed
    T v[N];
  } s_;
  size_t n_ = 0;
  std::vector<T> heap_;
};

}  // namespace quadsun
