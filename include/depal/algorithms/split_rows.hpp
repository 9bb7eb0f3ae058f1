#pragma once
// Row-parallel work on the detector's two threads: an image pass whose rows are independent
// (each row's result depends only on the input) runs its upper half on the calling thread and
// its lower half on a second one. Each half writes only its own rows' output (or its own
// accumulator), so the result is the same as one pass over all rows.

#include <future>

namespace depal::algo {

/// Images with fewer pixels are passed on one thread: a second thread costs more than the half
/// it saves there (a 151 x 401 sweep's filter takes ~0.6 ms; on a loaded machine the helper
/// thread may wait milliseconds to be scheduled).
inline constexpr long kMinSplitPixels = 100000;

/// True when an image of `pixels` pixels is worth splitting (`parallel` asked for).
inline bool split_worthwhile(bool parallel, long pixels) {
  return parallel && pixels >= kMinSplitPixels;
}

/// Calls pass(0, mid, 0) and pass(mid, rows, 1) (mid = rows / 2), the second on another thread
/// when `parallel` (and rows >= 2), else both on the calling thread, in that order. Returns when
/// both are done; an exception of either half is rethrown.
template <class Pass>
void split_rows(int rows, bool parallel, Pass&& pass) {
  const int mid = rows / 2;
  if (!parallel || rows < 2) {
    pass(0, mid, 0);
    pass(mid, rows, 1);
    return;
  }
  auto lower = std::async(std::launch::async, [&] { pass(mid, rows, 1); });
  pass(0, mid, 0);
  lower.get();
}

}  // namespace depal::algo
