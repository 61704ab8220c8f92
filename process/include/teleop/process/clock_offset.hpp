// Each peer's clock offset, NTP style, from the heartbeats' round trips (no
// DDS here; Peers feeds it). Every heartbeat carries its sender's
// CLOCK_MONOTONIC at the write (send_ns) and, for each peer it heard from,
// an echo: that peer's send_ns of the newest heartbeat received from it and
// the local CLOCK_MONOTONIC when it was taken. When peer P's heartbeat,
// taken here at t4 and sent at t3 on P's clock, echoes our heartbeat sent
// at t1 (our clock) and taken by P at t2 (P's clock):
//
//   round trip  δ = (t4 − t1) − (t3 − t2)
//   offset      θ = ((t2 − t1) + (t3 − t4)) / 2     (P's clock minus ours)
//
// With the one-way delays d1 (us → P, including the time the heartbeat sat
// in P's reader before P took it) and d2 (P → us) non-negative and the two
// clocks running at the same rate, θ is the true offset ± (d1 − d2)/2 and
// δ = d1 + d2, so the offset lies within θ ± δ/2: the uncertainty reported.
// Per peer the sample with the smallest δ of the last kWindow accepted ones
// is kept (a sliding window, so that an offset drifting with the clocks'
// rates is followed: at 10 heartbeats a second the window spans about
// 6.4 s).
//
// Drift adds to the error. With P's clock running at rate 1 + ρ relative to
// ours and P holding our echo for H (its t3 − t2, at most about one
// heartbeat period, 100 ms, plus a loop's lateness), δ = d1 + d2 − ρH, and
// |θ − θ_mid| ≤ δ/2 + |ρ|H/2, θ_mid being the offset halfway through H.
// Clocks within ±200 ppm of true time give |ρ| ≤ 400 ppm, so the extra
// term is at most 400 ppm × 100 ms / 2 = 20 µs (10 µs for a relative rate
// of ±200 ppm); drift_bound_ns() reports it for the kept sample. The
// offset also moves by ρ × the sample's age after it was taken (at most
// 2.6 ms over a whole 6.4 s window at 400 ppm; nil on one host, where
// every process shares CLOCK_MONOTONIC).
//
// A sample is rejected (and counted) when δ < 0 (impossible for a real
// round trip: a corrupt or reordered echo) or when t1 is not one of our
// last kSent heartbeats (stale: P echoes one from an earlier run or from
// long ago, where the drift term above would be unbounded). Nothing here
// allocates: fixed arrays for the peers, their windows and our sends.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace teleop::process {

// One peer's estimator.
class ClockOffset {
 public:
  static constexpr std::size_t kWindow = 64;

  struct Estimate {
    bool valid = false;               // at least one accepted sample
    std::int64_t offset_ns = 0;       // θ of the kept sample: the peer's clock minus ours
    std::int64_t uncertainty_ns = 0;  // its δ / 2
    std::int64_t round_trip_min_ns = 0;
    std::int64_t round_trip_median_ns = 0;  // over the window
    std::int64_t drift_bound_ns = 0;        // 400 ppm × H / 2 of the kept sample (see above)
    std::int64_t taken_at_ns = 0;           // our clock (t4) when the kept sample came
  };

  // Adds a sample whose t1 is known to be ours and recent (the wire's
  // stamps: t1, t4 our clock, t2, t3 the peer's); false (counted as
  // negative_round_trip) when δ < 0.
  bool add(std::uint64_t t1, std::uint64_t t2, std::uint64_t t3, std::uint64_t t4) noexcept;
  Estimate estimate() const noexcept;

  std::uint64_t samples() const noexcept { return samples_; }
  std::uint64_t negative_round_trip = 0;
  std::uint64_t stale = 0;
  std::uint64_t implausible = 0;  // a heartbeat with echo_count beyond the array

 private:
  struct Sample {
    std::int64_t offset_ns = 0;
    std::int64_t round_trip_ns = 0;
    std::int64_t hold_ns = 0;
    std::int64_t t4 = 0;
  };
  std::array<Sample, kWindow> window_{};
  std::size_t next_ = 0;
  std::size_t filled_ = 0;
  std::uint64_t samples_ = 0;
};

// The estimators of every peer of one process, our recent sends, and what
// we heard last from each peer (the echoes our heartbeats carry).
class ClockOffsets {
 public:
  static constexpr std::size_t kPeers = 32;
  static constexpr std::size_t kSent = 16;

  struct Peer {
    std::uint8_t role = 0;
    std::uint32_t instance = 0;
    bool heard = false;               // peer_send_ns / local_recv_ns set
    std::uint64_t peer_send_ns = 0;   // its newest heartbeat's send_ns
    std::uint64_t local_recv_ns = 0;  // our clock when we took it
    ClockOffset offset;
  };

  // We sent a heartbeat stamped send_ns.
  void sent(std::uint64_t send_ns) noexcept;
  // We took peer (role, instance)'s heartbeat stamped send_ns at recv_ns.
  // Null when the table is full (the peer is then left out).
  Peer* heard(std::uint8_t role, std::uint32_t instance, std::uint64_t send_ns,
              std::uint64_t recv_ns) noexcept;
  // That heartbeat (peer's send_ns t3, taken at t4) echoed ours: sent at
  // t1, taken by the peer at t2. Rejected (counted in `from`) when t1 is
  // not among our last kSent sends or δ < 0.
  bool echo(Peer& from, std::uint64_t t1, std::uint64_t t2, std::uint64_t t3,
            std::uint64_t t4) const noexcept;

  std::size_t size() const noexcept { return used_; }
  const Peer& operator[](std::size_t i) const noexcept { return peers_[i]; }

 private:
  bool sent_recently(std::uint64_t t1) const noexcept;
  std::array<Peer, kPeers> peers_{};
  std::size_t used_ = 0;
  std::array<std::uint64_t, kSent> sent_{};
  std::size_t sent_next_ = 0;
  std::size_t sent_filled_ = 0;
};

}  // namespace teleop::process
