// core/spsc_queue.hpp: a fixed-capacity single-producer/single-consumer queue, for what leaves a real-time loop
// (log records, reports) to a thread that may block on I/O. Written by hand: Boost.Lockfree's spsc_queue does the
// same, but the project has no Boost, and a ring over two atomic indices is the whole of it.
//
// The producer never waits and never allocates: push() on a full queue drops the item and counts it (a slow
// consumer costs log lines, never a deadline). Items are copied into preallocated slots.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <vector>

namespace prescient::core {

template <typename T>
class SpscQueue {
 public:
  // capacity items, each a copy of prototype (so that items holding buffers are sized once, here)
  explicit SpscQueue(std::size_t capacity, const T& prototype = T()) : slots_(capacity + 1, prototype) {
    if (capacity == 0) throw std::invalid_argument("SpscQueue: capacity must be > 0");
  }
  SpscQueue(const SpscQueue&) = delete;
  SpscQueue& operator=(const SpscQueue&) = delete;

  // producer: copies item in; false (and counted) when the queue is full
  bool push(const T& item) {
    const std::size_t head = head_.load(std::memory_order_relaxed);
    const std::size_t next = head + 1 == slots_.size() ? 0 : head + 1;
    if (next == tail_.load(std::memory_order_acquire)) {
      dropped_.fetch_add(1, std::memory_order_relaxed);
      return false;
    }
    slots_[head] = item;
    head_.store(next, std::memory_order_release);
    return true;
  }
  // consumer: copies the oldest item out; false when the queue is empty
  bool pop(T& item) {
    const std::size_t tail = tail_.load(std::memory_order_relaxed);
    if (tail == head_.load(std::memory_order_acquire)) return false;
    item = slots_[tail];
    tail_.store(tail + 1 == slots_.size() ? 0 : tail + 1, std::memory_order_release);
    return true;
  }
  std::size_t capacity() const { return slots_.size() - 1; }
  // items push() could not take
  std::uint64_t dropped() const { return dropped_.load(std::memory_order_relaxed); }

 private:
  std::vector<T> slots_;
  alignas(64) std::atomic<std::size_t> head_{0};  // next slot the producer writes
  alignas(64) std::atomic<std::size_t> tail_{0};  // next slot the consumer reads
  std::atomic<std::uint64_t> dropped_{0};
};

}  // namespace prescient::core
