#include "teleop/process/clock_offset.hpp"

#include <algorithm>

namespace teleop::process {

namespace {
// Unsigned wire stamps, differences taken modulo 2^64 and read as signed.
std::int64_t diff(std::uint64_t a, std::uint64_t b) noexcept {
  return static_cast<std::int64_t>(a - b);
}
}  // namespace

bool ClockOffset::add(std::uint64_t t1, std::uint64_t t2, std::uint64_t t3,
                      std::uint64_t t4) noexcept {
  // Differences of one clock's stamps are small; t2 − t1 and t3 − t4 span
  // the offset, however far apart the clocks are set (up to 292 years).
  const std::int64_t round_trip = diff(t4, t1) - diff(t3, t2);
  if (round_trip < 0) {
    ++negative_round_trip;
    return false;
  }
  const std::int64_t a = diff(t2, t1);
  const std::int64_t b = diff(t3, t4);
  // (a + b) / 2 without overflowing.
  window_[next_] = {.offset_ns = a / 2 + b / 2 + (a % 2 + b % 2) / 2,
                    .round_trip_ns = round_trip,
                    .hold_ns = diff(t3, t2),
                    .t4 = static_cast<std::int64_t>(t4)};
  next_ = (next_ + 1) % kWindow;
  filled_ = std::min(filled_ + 1, kWindow);
  ++samples_;
  return true;
}

ClockOffset::Estimate ClockOffset::estimate() const noexcept {
  Estimate e;
  if (filled_ == 0) return e;
  std::array<std::int64_t, kWindow> trips{};
  const Sample* best = &window_[0];
  for (std::size_t i = 0; i < filled_; ++i) {
    trips[i] = window_[i].round_trip_ns;
    // Ties: the newest (least drift since).
    if (window_[i].round_trip_ns < best->round_trip_ns ||
        (window_[i].round_trip_ns == best->round_trip_ns && window_[i].t4 > best->t4)) {
      best = &window_[i];
    }
  }
  const auto mid = trips.begin() + static_cast<std::ptrdiff_t>(filled_ / 2);
  std::nth_element(trips.begin(), mid, trips.begin() + static_cast<std::ptrdiff_t>(filled_));
  e.valid = true;
  e.offset_ns = best->offset_ns;
  e.uncertainty_ns = (best->round_trip_ns + 1) / 2;  // rounded up: still a bound
  e.round_trip_min_ns = best->round_trip_ns;
  e.round_trip_median_ns = *mid;
  e.drift_bound_ns = std::max<std::int64_t>(best->hold_ns, 0) / 5000;  // 400e-6 / 2
  e.taken_at_ns = best->t4;
  return e;
}

void ClockOffsets::sent(std::uint64_t send_ns) noexcept {
  sent_[sent_next_] = send_ns;
  sent_next_ = (sent_next_ + 1) % kSent;
  sent_filled_ = std::min(sent_filled_ + 1, kSent);
}

bool ClockOffsets::sent_recently(std::uint64_t t1) const noexcept {
  for (std::size_t i = 0; i < sent_filled_; ++i) {
    if (sent_[i] == t1) return true;
  }
  return false;
}

ClockOffsets::Peer* ClockOffsets::heard(std::uint8_t role, std::uint32_t instance,
                                        std::uint64_t send_ns, std::uint64_t recv_ns) noexcept {
  Peer* p = nullptr;
  for (std::size_t i = 0; i < used_ && !p; ++i) {
    if (peers_[i].role == role && peers_[i].instance == instance) p = &peers_[i];
  }
  if (!p) {
    if (used_ == kPeers) return nullptr;
    p = &peers_[used_++];
    p->role = role;
    p->instance = instance;
  }
  p->heard = true;
  p->peer_send_ns = send_ns;
  p->local_recv_ns = recv_ns;
  return p;
}

bool ClockOffsets::echo(Peer& from, std::uint64_t t1, std::uint64_t t2, std::uint64_t t3,
                        std::uint64_t t4) const noexcept {
  if (!sent_recently(t1)) {
    ++from.offset.stale;
    return false;
  }
  return from.offset.add(t1, t2, t3, t4);
}

}  // namespace teleop::process
