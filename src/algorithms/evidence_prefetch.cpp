#include "depal/algorithms/evidence_prefetch.hpp"

#include <algorithm>
#include <utility>

namespace depal::algo {

namespace {

constexpr size_t kLookahead = 3;

bool same_request(const EvidencePrefetch::Request& r, const OrientedBox& box, const Vec2& seed) {
  return r.box.T_world_box.matrix() == box.T_world_box.matrix() && r.box.size_mm == box.size_mm &&
         r.seed_pixel == seed;
}

}  // namespace

EvidencePrefetch::EvidencePrefetch(const OrganizedCloud& cloud, const SensorRays& rays,
                                   const EvidenceConfig& config, std::span<const double> lengths,
                                   std::vector<Request> requests, int vertex_count, bool parallel,
                                   const EvidenceLimits* limits, bool more_follow)
    : cloud_(cloud),
      rays_(rays),
      config_(config),
      lengths_(lengths),
      limits_(limits),
      more_follow_(more_follow) {
  for (Request& r : requests) items_.push_back({std::move(r), State::kPending, {}});
  skipped_vertex_.assign(static_cast<size_t>(std::max(0, vertex_count)), 0);
  if (parallel && (items_.size() >= 2 || more_follow))
    worker_ = std::thread(&EvidencePrefetch::work, this);
}

EvidencePrefetch::~EvidencePrefetch() {
  {
    const std::lock_guard lock(mutex_);
    stop_ = true;
  }
  advanced_.notify_all();
  if (worker_.joinable()) worker_.join();
}

void EvidencePrefetch::skip_vertex(int vertex) {
  const std::lock_guard lock(mutex_);
  if (vertex >= 0 && static_cast<size_t>(vertex) < skipped_vertex_.size())
    skipped_vertex_[static_cast<size_t>(vertex)] = 1;
}

void EvidencePrefetch::append_last(std::vector<Request> requests) {
  {
    const std::lock_guard lock(mutex_);
    for (Request& r : requests) items_.push_back({std::move(r), State::kPending, {}});
    more_follow_ = false;
  }
  advanced_.notify_all();
}

size_t EvidencePrefetch::next_pending() {
  size_t k = next_;
  for (; k < items_.size(); ++k) {
    Item& it = items_[k];
    if (it.state != State::kPending) continue;
    const int v = it.request.vertex;
    if (v < 0 || static_cast<size_t>(v) >= skipped_vertex_.size() ||
        !skipped_vertex_[static_cast<size_t>(v)])
      break;
    it.state = State::kDropped;
  }
  return k;
}

size_t EvidencePrefetch::ahead(size_t k) const {
  size_t n = 0;
  for (size_t j = next_; j < k; ++j) n += items_[j].state == State::kDone;
  return n;
}

// A request never changes once added (and a deque's items stay in place when others are added),
// so it is read without the lock.
void EvidencePrefetch::run(std::unique_lock<std::mutex>& lock, Item& it, EvidenceWorkspace& ws) {
  it.state = State::kRunning;
  lock.unlock();
  BoxEvidence ev = measure_box(cloud_, it.request.box, it.request.seed_pixel, rays_, config_, ws,
                               lengths_, limits_);
  lock.lock();
  it.evidence = std::move(ev);
  it.state = State::kDone;
  done_.notify_all();
}

// The worker measures the next pending requests, not more than kLookahead results ahead of the
// caller (a verified box may drop the next few), and waits for the last requests when they follow.
void EvidencePrefetch::work() {
  EvidenceWorkspace ws;
  std::unique_lock lock(mutex_);
  while (!stop_) {
    const size_t k = next_pending();
    if (k >= items_.size() && !more_follow_) break;
    if (k >= items_.size() || ahead(k) >= kLookahead)
      advanced_.wait(lock);
    else
      run(lock, items_[k], ws);
  }
}

BoxEvidence EvidencePrefetch::measure(const OrientedBox& box, const Vec2& seed_pixel,
                                      EvidenceWorkspace& ws) {
  std::unique_lock lock(mutex_);
  size_t k = next_;
  while (k < items_.size() && !same_request(items_[k].request, box, seed_pixel)) ++k;
  if (k < items_.size()) {
    for (size_t j = next_; j < k; ++j)
      if (items_[j].state == State::kPending) items_[j].state = State::kDropped;
    next_ = k + 1;
    advanced_.notify_all();
    Item& it = items_[k];
    // While the worker measures this one, the caller measures a later one.
    while (it.state == State::kRunning) {
      const size_t j = next_pending();
      if (j < items_.size() && ahead(j) < kLookahead)
        run(lock, items_[j], ws);
      else
        done_.wait(lock);
    }
    if (it.state == State::kDone) {
      it.state = State::kDropped;
      ++measured_ahead_;
      return std::move(it.evidence);
    }
    it.state = State::kDropped;  // not started (or dropped): measured here
  }
  lock.unlock();
  return measure_box(cloud_, box, seed_pixel, rays_, config_, ws, lengths_, limits_);
}

}  // namespace depal::algo
