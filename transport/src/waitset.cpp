#include "teleop/transport/waitset.hpp"

#include <algorithm>
#include <type_traits>

#include "dds_util.hpp"

namespace teleop::transport {

static_assert(std::is_same_v<dds_attach_t, std::intptr_t>,
              "wait() tokens must mirror dds_attach_t");

ReadCondition::ReadCondition(const detail::NodePtr& reader_node) {
  const std::string who = "ReadCondition(" + reader_node->name + ")";
  const dds_entity_t c =
      detail::check(dds_create_readcondition(reader_node->entity.get(), DDS_ANY_STATE), who,
                    "dds_create_readcondition");
  node_ = detail::make_node(c, reader_node, nullptr, who);
}

bool ReadCondition::triggered() const noexcept { return dds_triggered(handle()) > 0; }

// Guard conditions and waitsets hang off the library root
// (DDS_CYCLONEDDS_HANDLE), not a participant: Cyclone only lets a waitset
// attach entities within its own parent's scope, and a root-owned waitset
// can wait on readers of every participant/domain in the process (tests use
// two domains; a shutdown guard serves all loops).
GuardCondition::GuardCondition() {
  const dds_entity_t g = detail::check(dds_create_guardcondition(DDS_CYCLONEDDS_HANDLE),
                                       "GuardCondition", "dds_create_guardcondition");
  node_ = detail::make_node(g, nullptr, nullptr, "GuardCondition");
}

Status GuardCondition::trigger() const noexcept {
  return Status{dds_set_guardcondition(handle(), true)};
}
Status GuardCondition::reset() const noexcept {
  return Status{dds_set_guardcondition(handle(), false)};
}
bool GuardCondition::triggered() const noexcept {
  bool t = false;
  return dds_read_guardcondition(handle(), &t) == DDS_RETCODE_OK && t;
}

WaitSet::WaitSet() {
  const dds_entity_t ws =
      detail::check(dds_create_waitset(DDS_CYCLONEDDS_HANDLE), "WaitSet", "dds_create_waitset");
  node_ = detail::make_node(ws, nullptr, nullptr, "WaitSet");
}

void WaitSet::attach_node(const detail::NodePtr& condition, std::intptr_t token) {
  detail::check(dds_waitset_attach(handle(), condition->entity.get(), token), "WaitSet",
                "dds_waitset_attach(" + condition->name + ")");
  attached_.push_back(condition);
}

void WaitSet::detach_node(const detail::NodePtr& condition) {
  detail::check(dds_waitset_detach(handle(), condition->entity.get()), "WaitSet",
                "dds_waitset_detach(" + condition->name + ")");
  attached_.erase(std::remove(attached_.begin(), attached_.end(), condition), attached_.end());
}

void WaitSet::attach(const ReadCondition& condition, std::intptr_t token) {
  attach_node(condition.node(), token);
}
void WaitSet::attach(const GuardCondition& condition, std::intptr_t token) {
  attach_node(condition.node(), token);
}
void WaitSet::detach(const ReadCondition& condition) { detach_node(condition.node()); }
void WaitSet::detach(const GuardCondition& condition) { detach_node(condition.node()); }

std::int32_t WaitSet::wait(std::chrono::nanoseconds timeout) const noexcept {
  return dds_waitset_wait(handle(), nullptr, 0, detail::to_dds_timeout(timeout));
}

std::int32_t WaitSet::wait(std::chrono::nanoseconds timeout,
                           std::span<std::intptr_t> out) const noexcept {
  return dds_waitset_wait(handle(), out.data(), out.size(), detail::to_dds_timeout(timeout));
}

}  // namespace teleop::transport
