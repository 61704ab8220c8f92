#include "teleop/transport/error.hpp"

#include <utility>

#include "dds_util.hpp"

namespace teleop::transport {

const char* retcode_text(std::int32_t rc) noexcept { return dds_strretcode(rc); }

namespace {
std::string compose(const std::string& entity, const std::string& call, std::int32_t rc,
                    const std::string& detail) {
  std::string s =
      entity + ": " + call + " failed: " + retcode_text(rc) + " (" + std::to_string(rc) + ")";
  if (!detail.empty()) s += ": " + detail;
  return s;
}
}  // namespace

TransportError::TransportError(std::string entity, std::string call, std::int32_t rc,
                               std::string detail)
    : std::runtime_error(compose(entity, call, rc, detail)),
      entity_(std::move(entity)),
      call_(std::move(call)),
      rc_(rc),
      detail_(std::move(detail)) {}

bool Status::timed_out() const noexcept { return rc_ == DDS_RETCODE_TIMEOUT; }

namespace detail {
void fail(std::string_view entity, std::string_view call, dds_return_t rc, std::string detail) {
  throw TransportError(std::string(entity), std::string(call), rc, std::move(detail));
}
}  // namespace detail

}  // namespace teleop::transport
