// Series<T>: a per-frame array (poses, translations) that either owns its values or views a
// contiguous range of another series' values, sharing their storage.
//
// The joint data of a trial whose every frame has both segments' poses is those poses: a view
// costs nothing, where a copy of R, S, t and d is about 100 bytes per frame (10 MB and 10 ms at
// 100 000 frames). Reads are the same for both (a pointer and an index). A write through a view,
// or to storage another series shares, first copies the values it sees (copy on write), so a
// series behaves as a value, like the std::vector it replaces. There is no writing operator[]
// (an innocent read of a non-const series would copy a view): writers take writable(), which
// does that check once, and index the pointer.
#pragma once
#include <cstddef>
#include <memory>
#include <utility>
#include <vector>

namespace jointfit {

template <class T>
class Series {
 public:
  Series() = default;
  explicit Series(std::size_t n, const T& value = T()) { assign(n, value); }
  Series(const Series&) = default;
  Series& operator=(const Series&) = default;
  Series(Series&& o) noexcept : store_(std::move(o.store_)), data_(o.data_), size_(o.size_) { o.data_ = nullptr; o.size_ = 0; }
  Series& operator=(Series&& o) noexcept {
    if (this != &o) {
      store_ = std::move(o.store_);
      data_ = o.data_;
      size_ = o.size_;
      o.data_ = nullptr;
      o.size_ = 0;
    }
    return *this;
  }

  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  const T& operator[](std::size_t i) const { return data_[i]; }
  const T* begin() const { return data_; }
  const T* end() const { return data_ + size_; }
  const T& back() const { return data_[size_ - 1]; }

  /// The values [offset, offset + n) without a copy; they stay alive while the view does.
  Series view(std::size_t offset, std::size_t n) const {
    Series s;
    s.store_ = store_;
    s.data_ = data_ + offset;
    s.size_ = n;
    return s;
  }
  /// True when this series and `other` read the same storage (a view, or a copy not yet written).
  bool sharesWith(const Series& other) const { return store_ && store_ == other.store_; }

  /// Unshared, whole storage to write into (copies first if shared or a view).
  T* writable() {
    own();
    return data_;
  }

  void reserve(std::size_t n) {
    own();
    store_->reserve(n);
    data_ = store_->data();
  }
  void resize(std::size_t n) {
    own();
    store_->resize(n);
    sync();
  }
  void assign(std::size_t n, const T& value) {
    store_ = std::make_shared<std::vector<T>>(n, value);
    sync();
  }
  void push_back(const T& value) {
    own();
    store_->push_back(value);
    sync();
  }
  void clear() {
    own();
    store_->clear();
    sync();
  }

 private:
  // After this the storage is ours alone and holds exactly the values seen.
  void own() {
    if (store_ && store_.use_count() == 1 && data_ == store_->data() && size_ == store_->size()) return;
    store_ = store_ ? std::make_shared<std::vector<T>>(data_, data_ + size_) : std::make_shared<std::vector<T>>();
    sync();
  }
  void sync() {
    data_ = store_->data();
    size_ = store_->size();
  }

  std::shared_ptr<std::vector<T>> store_;
  T* data_ = nullptr;
  std::size_t size_ = 0;
};

}  // namespace jointfit
