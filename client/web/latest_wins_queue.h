// LatestWinsQueue: eddyd's viewer model for one browser — at most one frame
// in flight (being written to the socket) and one pending; a newer frame
// replaces the pending one and counts as skipped. Memory per browser is two
// frames whatever the browser's speed, and the producer never waits.
//
// Not thread-safe: each browser's queue is used on its connection's strand.
//
// Example:
//   if (std::optional<F> now = queue.Push(frame)) StartWrite(*now);
//   ... on write completion:
//   if (std::optional<F> next = queue.WriteDone()) StartWrite(*next);

#ifndef EDDY_CLIENT_WEB_LATEST_WINS_QUEUE_H_
#define EDDY_CLIENT_WEB_LATEST_WINS_QUEUE_H_

#include <cstdint>
#include <optional>
#include <utility>

namespace eddy::web {

template <typename T>
class LatestWinsQueue {
 public:
  // Offers `item`. Returns it when nothing is in flight (the caller writes
  // it now, and it is in flight until WriteDone); otherwise keeps it as the
  // pending item, replacing (and counting as skipped) an older one.
  std::optional<T> Push(T item) {
    if (!in_flight_) {
      in_flight_ = true;
      return item;
    }
    if (pending_.has_value()) ++skipped_;
    pending_ = std::move(item);
    return std::nullopt;
  }

  // The in-flight write finished. Returns the pending item, now in flight,
  // if there is one; otherwise nothing is in flight.
  std::optional<T> WriteDone() {
    if (!pending_.has_value()) {
      in_flight_ = false;
      return std::nullopt;
    }
    std::optional<T> next = std::move(pending_);
    pending_.reset();
    return next;
  }

  // Items replaced while pending since the previous call.
  uint64_t TakeSkipped() { return std::exchange(skipped_, 0); }

  bool in_flight() const { return in_flight_; }
  bool has_pending() const { return pending_.has_value(); }
  // The pending item. REQUIRES: has_pending().
  const T& pending() const { return *pending_; }

 private:
  bool in_flight_ = false;
  std::optional<T> pending_;
  uint64_t skipped_ = 0;
};

}  // namespace eddy::web

#endif  // EDDY_CLIENT_WEB_LATEST_WINS_QUEUE_H_
