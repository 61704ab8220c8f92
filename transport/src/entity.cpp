#include "teleop/transport/entity.hpp"

#include <type_traits>

#include "dds_util.hpp"

namespace teleop::transport {

static_assert(std::is_same_v<EntityHandle, dds_entity_t>, "EntityHandle must mirror dds_entity_t");

void Entity::reset() noexcept {
  if (handle_ > 0) {
    // The result is deliberately ignored: nothing useful can be done about a
    // failed delete in a destructor, and the Node tree guarantees the entity
    // was not already deleted through its parent.
    (void)dds_delete(handle_);
  }
  handle_ = 0;
}

}  // namespace teleop::transport
