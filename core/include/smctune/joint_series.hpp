#pragma once
// A time series of joint vectors of any arm, stored flat: sample k's n values are entries
// k n .. k n + n - 1 of one buffer, so a run of a 6- or a 7-joint arm records into the same type
// without a heap allocation per sample once reserved, and a sample of a size known at compile time
// (a UR set's Vec6) is appended by a fixed-size copy.
#include <algorithm>
#include <cstddef>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>

#include <Eigen/Core>

namespace smctune {

class JointSeries {
 public:
  using Sample = Eigen::Map<const Eigen::VectorXd>;
  using MutableSample = Eigen::Map<Eigen::VectorXd>;

  JointSeries() = default;
  /// `samples` samples of `joints` zeros.
  JointSeries(std::size_t samples, int joints) : joints_(joints) {
    grow(samples * static_cast<std::size_t>(joints));
    used_ = samples * static_cast<std::size_t>(joints);
    std::fill(data(), data() + used_, 0.0);
  }
  JointSeries(const JointSeries& o) : joints_(o.joints_) { *this = o; }
  JointSeries& operator=(const JointSeries& o) {
    if (this == &o) return *this;
    joints_ = o.joints_;
    used_ = 0;
    grow(o.used_);
    std::copy(o.data(), o.data() + o.used_, data());
    used_ = o.used_;
    return *this;
  }
  JointSeries(JointSeries&& o) noexcept { *this = std::move(o); }
  JointSeries& operator=(JointSeries&& o) noexcept {  // `o` is left empty
    joints_ = std::exchange(o.joints_, 0);
    used_ = std::exchange(o.used_, 0);
    capacity_ = std::exchange(o.capacity_, 0);
    buffer_ = std::move(o.buffer_);
    return *this;
  }

  int joints() const { return joints_; }
  std::size_t size() const { return joints_ > 0 ? used_ / static_cast<std::size_t>(joints_) : 0; }
  bool empty() const { return used_ == 0; }
  /// Appends a sample. The first one of an empty series sets the joint count; a later one of
  /// another size is a programming error (std::invalid_argument).
  template <class V>
  void push_back(const Eigen::MatrixBase<V>& v) {
    constexpr int kSize = V::SizeAtCompileTime;
    const int n = kSize > 0 ? kSize : static_cast<int>(v.size());
    if (n != joints_) {
      if (used_ != 0)
        throw std::invalid_argument("JointSeries: a sample of " + std::to_string(n) + " joints after samples of " +
                                    std::to_string(joints_));
      joints_ = n;
    }
    if (used_ + static_cast<std::size_t>(n) > capacity_) grow(std::max(2 * capacity_, used_ + static_cast<std::size_t>(n)));
    Eigen::Map<Eigen::Matrix<double, kSize, 1>>(data() + used_, n) = v;
    used_ += static_cast<std::size_t>(n);
  }
  void pop_back() { used_ -= static_cast<std::size_t>(joints_); }
  Sample operator[](std::size_t k) const { return Sample(data() + k * static_cast<std::size_t>(joints_), joints_); }
  MutableSample operator[](std::size_t k) {
    return MutableSample(data() + k * static_cast<std::size_t>(joints_), joints_);
  }
  /// Sample k as a vector of N entries known at compile time (N = the series' joints), or of
  /// Eigen::Dynamic entries.
  template <int N>
  Eigen::Map<const Eigen::Matrix<double, N, 1>> sample(std::size_t k) const {
    return Eigen::Map<const Eigen::Matrix<double, N, 1>>(data() + k * static_cast<std::size_t>(joints_), joints_);
  }
  Sample front() const { return (*this)[0]; }
  Sample back() const { return (*this)[size() - 1]; }
  MutableSample front() { return (*this)[0]; }
  MutableSample back() { return (*this)[size() - 1]; }
  /// Empties the series, keeping its buffer (the next sample sets the joint count again).
  void clear() {
    used_ = 0;
    joints_ = 0;
  }
  /// Room for `samples` samples of `joints` joints (an empty series takes that joint count).
  void reserve(std::size_t samples, int joints) {
    if (used_ == 0) joints_ = joints;
    grow(samples * static_cast<std::size_t>(joints));
  }
  /// Samples of the current joint count the buffer holds without reallocating.
  std::size_t capacity() const { return joints_ > 0 ? capacity_ / static_cast<std::size_t>(joints_) : 0; }
  /// The flat buffer (sample-major), size() * joints() values.
  double* data() { return buffer_.get(); }
  const double* data() const { return buffer_.get(); }
  std::size_t values() const { return used_; }
  bool operator==(const JointSeries& o) const {
    return joints_ == o.joints_ && used_ == o.used_ && std::equal(data(), data() + used_, o.data());
  }
  bool operator!=(const JointSeries& o) const { return !(*this == o); }

 private:
  /// Room for `values` values in all, the values in use kept (spare entries are not initialised:
  /// reserving costs no pass over the buffer).
  void grow(std::size_t values) {
    if (values <= capacity_) return;
    std::unique_ptr<double[]> bigger(new double[values]);
    std::copy(data(), data() + used_, bigger.get());
    buffer_ = std::move(bigger);
    capacity_ = values;
  }
  int joints_ = 0;
  std::size_t used_ = 0;      ///< values in use
  std::size_t capacity_ = 0;  ///< values the buffer holds
  std::unique_ptr<double[]> buffer_;
};

}  // namespace smctune
