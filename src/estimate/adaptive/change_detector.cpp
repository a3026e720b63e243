#include "accelid/estimate/adaptive/change_detector.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace accelid::adaptive {
namespace {

// The first values after reset() are counted at once and the sums start after them (a change there is
// signalled that much later): f's lower bound needs some hundred values beyond the first block.
constexpr long kWarmup = 8 * ChangeDetector::kBlock;

}  // namespace

void ChangeDetector::reset() noexcept {
  up_ = down_ = 0.0;
  run_up_ = run_sum_up_ = run_down_ = run_sum_down_ = 0.0;
  shift_ = 0.0;
  queue_head_ = queue_size_ = holdoff_ = 0;
  block_head_ = 0;
  block_sum_ = 0.0;
  counted_ = 0;
  mean_block_square_ = mean_square_ = 0.0;
  ratio_ = 1.0;
}

bool ChangeDetector::push(double v_in, double variance_ratio) noexcept {
  const double v = std::clamp(v_in, -clip_, clip_);
  const double w = variance_ratio > 1.0 ? v / std::sqrt(variance_ratio) : v;
  const auto accumulate = [&](double& sum, double& run, double& run_sum, double signed_w, double signed_v) {
    if (sum == 0.0) run = run_sum = 0.0;
    sum = std::max(0.0, sum + signed_w - drift_);
    run += 1.0;
    run_sum += signed_v;
  };
  accumulate(up_, run_up_, run_sum_up_, w, v);
  accumulate(down_, run_down_, run_sum_down_, -w, -v);
  const bool up = up_ > threshold_;
  if (!up && !(down_ > threshold_)) return false;
  shift_ = up ? run_sum_up_ / run_up_ : -(run_sum_down_ / run_down_);
  up_ = down_ = 0.0;
  return true;
}

bool ChangeDetector::push_identified(double v, bool apply) noexcept {
  if (counted_ < kWarmup) {
    // The first values (the start-up fit has assumed a level there) are counted at once, the sums wait.
    if (std::isfinite(v)) count(std::clamp(v, -clip_, clip_));
    return false;
  }
  const bool alarm = push(v, apply ? ratio_ : 1.0);
  if (std::isfinite(v)) identify(std::clamp(v, -clip_, clip_), alarm);
  return alarm;
}

double ChangeDetector::identified_ratio() const noexcept {
  if (counted_ < kBlock || !(mean_square_ > 0.0)) return std::numeric_limits<double>::quiet_NaN();
  return mean_block_square_ / mean_square_;
}

void ChangeDetector::identify(double v, bool alarm) noexcept {
  if (alarm) {
    queue_size_ = 0;
    holdoff_ = kHoldoff;
    return;
  }
  if (holdoff_ > 0) {
    --holdoff_;
    return;
  }
  queue_[static_cast<std::size_t>((queue_head_ + queue_size_) % kQueue)] = v;
  ++queue_size_;
  // Count the oldest queued values: one beyond the delay, two while the queue drains after a raised sum
  // (bounded work per sample), and always the oldest of a full queue.
  const bool raised = std::max(up_, down_) > 0.5 * threshold_;
  int take = queue_size_ == kQueue ? 1 : 0;
  if (!raised) take = std::clamp(queue_size_ - kDelay, 0, 2);
  for (; take > 0; --take) {
    count(queue_[static_cast<std::size_t>(queue_head_)]);
    queue_head_ = (queue_head_ + 1) % kQueue;
    --queue_size_;
  }
}

void ChangeDetector::count(double v) noexcept {
  auto& oldest = block_[static_cast<std::size_t>(block_head_)];
  block_sum_ += v - oldest;
  oldest = v;
  block_head_ = (block_head_ + 1) % kBlock;
  ++counted_;
  mean_square_ += (v * v - mean_square_) / static_cast<double>(std::min<long>(counted_, kMemory));
  if (counted_ < kBlock) return;
  const double n = static_cast<double>(std::min<long>(counted_ - kBlock + 1, kMemory));
  mean_block_square_ += (block_sum_ * block_sum_ / kBlock - mean_block_square_) / n;
  if (!(mean_square_ > 0.0)) return;
  const double lower =
      mean_block_square_ / mean_square_ / (1.0 + kSignificance * std::sqrt(4.0 * kBlock / (3.0 * n)));
  ratio_ = std::clamp(lower, 1.0, kMaxRatio);
}

}  // namespace accelid::adaptive
