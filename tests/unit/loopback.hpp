// Loopback participants and a bounded take loop for the tests that run DDS
// (test_transport, test_security). No sleeps: the loop waits on a waitset.
#pragma once

#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <optional>

#include "teleop/transport/transport.hpp"

namespace teleop::test {

/// A participant on local domain `domain` with the loopback configuration;
/// with `external` (ExternalDomainId), participants on other local domains
/// with the same external id reach it through the loopback UDP stack.
inline transport::Participant loopback(std::uint32_t domain,
                                       std::optional<std::uint32_t> external = std::nullopt) {
  return transport::Participant(domain, transport::loopback_config_xml(domain, external));
}

/// Takes samples from `reader` whenever `ws` wakes, handing each valid one to
/// `on_sample(sample, info)`, until done() or the timeout. Returns done().
template <class T, class OnSample, class Done>
bool drain_until(const transport::WaitSet& ws, const transport::Reader<T>& reader,
                 OnSample&& on_sample, Done&& done,
                 std::chrono::nanoseconds timeout = std::chrono::seconds(10)) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    const std::int32_t rc = reader.take_all([&](const T& s, const transport::SampleInfo& info) {
      if (info.valid_data) on_sample(s, info);
    });
    EXPECT_GE(rc, 0) << transport::retcode_text(rc);
    if (done()) return true;
    const auto now = std::chrono::steady_clock::now();
    if (now >= deadline) return false;
    const std::int32_t w = ws.wait(deadline - now);
    EXPECT_GE(w, 0) << transport::retcode_text(w);
  }
}

}  // namespace teleop::test
