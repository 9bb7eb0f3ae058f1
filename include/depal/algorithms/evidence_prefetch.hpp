#pragma once
// The image tests of predicted hypotheses, measured ahead on a second thread (speed only).
//
// Recognition verifies its hypotheses one after the other, and a verified box changes which of
// the later ones are tested (its vertices are used up), so the order of the decisions is serial.
// The first image test of a hypothesis (measure_box on the unrefined pose) does not depend on
// those decisions, though: it is a pure function of the cloud, the pose and the seed pixel.
// EvidencePrefetch is given the predicted sequence of those first tests; a worker thread measures
// them in order while the caller decides, and measure() hands over the result measured ahead when
// the caller asks for exactly a predicted (pose, seed), else measures it on the caller's thread.
// The results are therefore the same as measure_box's whatever the prediction or the scheduling;
// a wrong prediction only costs time.

#include <condition_variable>
#include <deque>
#include <mutex>
#include <span>
#include <thread>
#include <vector>

#include "depal/algorithms/box_evidence.hpp"

namespace depal::algo {

class EvidencePrefetch {
 public:
  /// One predicted measurement.
  struct Request {
    OrientedBox box;
    Vec2 seed_pixel = Vec2::Zero();  ///< (col, row), as measure_box
    /// The scene vertex whose hypothesis this is (-1: none): skipped once skip_vertex(vertex).
    int vertex = -1;
  };

  /// `cloud`, `rays`, `config`, `lengths` and `limits` (measure_box's) are used by every
  /// measurement (kept by reference: they must outlive this object). The worker thread starts
  /// when `parallel` and there are >= 2 requests or `more_follow`. `more_follow`: the last
  /// requests come later (append_last); the worker waits for them when it has measured the others.
  EvidencePrefetch(const OrganizedCloud& cloud, const SensorRays& rays,
                   const EvidenceConfig& config, std::span<const double> lengths,
                   std::vector<Request> requests, int vertex_count, bool parallel,
                   const EvidenceLimits* limits = nullptr, bool more_follow = false);
  ~EvidencePrefetch();  ///< stops the worker after its current measurement
  EvidencePrefetch(const EvidencePrefetch&) = delete;
  EvidencePrefetch& operator=(const EvidencePrefetch&) = delete;

  /// measure_box(cloud, box, seed_pixel, rays, config, ws, lengths, limits): the worker's result
  /// when (box, seed_pixel) is bit for bit the next predicted request at or after the previous
  /// match (the requests passed over are dropped), else measured here with ws.
  BoxEvidence measure(const OrientedBox& box, const Vec2& seed_pixel, EvidenceWorkspace& ws);
  /// The remaining requests of this vertex will not be asked for.
  void skip_vertex(int vertex);
  /// Predicts `requests` after the ones given so far; no more follow.
  void append_last(std::vector<Request> requests);

  int measured_ahead() const { return measured_ahead_; }  ///< results handed over from the worker

 private:
  enum class State { kPending, kRunning, kDone, kDropped };
  struct Item {
    Request request;
    State state = State::kPending;
    BoxEvidence evidence;
  };
  void work();
  size_t next_pending();         // the first pending request from next_ (drops skipped ones)
  size_t ahead(size_t k) const;  // results measured in [next_, k), not yet handed over
  void run(std::unique_lock<std::mutex>& lock, Item& it, EvidenceWorkspace& ws);

  const OrganizedCloud& cloud_;
  const SensorRays& rays_;
  const EvidenceConfig& config_;
  std::span<const double> lengths_;
  const EvidenceLimits* limits_;
  std::deque<Item> items_;  // a deque: run() keeps a reference to an item while others are added
  std::vector<char> skipped_vertex_;
  size_t next_ = 0;  // the caller's position in items_
  bool stop_ = false;
  bool more_follow_ = false;
  int measured_ahead_ = 0;
  std::mutex mutex_;
  std::condition_variable done_;      // a measurement finished
  std::condition_variable advanced_;  // the caller moved on (or stop_)
  std::thread worker_;
};

}  // namespace depal::algo
