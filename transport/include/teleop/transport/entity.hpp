#pragma once
// Ownership of DDS entities.
//
// Entity is the move-only RAII handle: it dds_delete()s what it owns. Cyclone
// deletes an entity's children together with it, so a child handle outliving
// its parent would dangle. The wrappers (Participant, Topic, Writer, ...)
// therefore hold their entity in a shared detail::Node that also keeps its
// parent (and, for readers/writers, its topic) alive: the DDS tree is torn
// down leaf first no matter in which order the C++ objects go away, and a
// parent is never deleted under a live child. Copies of a wrapper share the
// same DDS entity.

#include <cstdint>
#include <memory>
#include <string>
#include <utility>

namespace teleop::transport {

/// Same representation as dds_entity_t (checked in entity.cpp); lets public
/// headers avoid dds/dds.h. Positive values are valid handles.
using EntityHandle = std::int32_t;

class Entity {
 public:
  constexpr Entity() noexcept = default;
  /// Takes ownership of a valid handle (> 0).
  constexpr explicit Entity(EntityHandle handle) noexcept : handle_(handle) {}
  ~Entity() { reset(); }

  Entity(const Entity&) = delete;
  Entity& operator=(const Entity&) = delete;
  Entity(Entity&& other) noexcept : handle_(other.release()) {}
  Entity& operator=(Entity&& other) noexcept {
    if (this != &other) {
      reset();
      handle_ = other.release();
    }
    return *this;
  }

  [[nodiscard]] constexpr EntityHandle get() const noexcept { return handle_; }
  constexpr explicit operator bool() const noexcept { return handle_ > 0; }
  /// Gives up ownership without deleting.
  [[nodiscard]] constexpr EntityHandle release() noexcept {
    const EntityHandle h = handle_;
    handle_ = 0;
    return h;
  }
  /// dds_delete()s the entity (and so its DDS children) now.
  void reset() noexcept;

 private:
  EntityHandle handle_ = 0;
};

namespace detail {

/// An owned entity plus what must outlive it. Members are destroyed in
/// reverse order: the entity first, then the references to its parents.
struct Node {
  Node(Entity e, std::shared_ptr<const Node> parent_node, std::shared_ptr<const Node> aux_node,
       std::string entity_name)
      : parent(std::move(parent_node)),
        aux(std::move(aux_node)),
        name(std::move(entity_name)),
        entity(std::move(e)) {}
  std::shared_ptr<const Node> parent;
  std::shared_ptr<const Node> aux;  // e.g. the topic of a reader/writer
  std::string name;                 // for error messages: "Writer<teleop/sensor>"
  Entity entity;
};
using NodePtr = std::shared_ptr<const Node>;

/// What every wrapper is: a shared reference to its Node, which the derived
/// class's constructor makes (passed to Wrapper(), or assigned to node_).
class Wrapper {
 public:
  [[nodiscard]] EntityHandle handle() const noexcept { return node_->entity.get(); }
  [[nodiscard]] const NodePtr& node() const noexcept { return node_; }

 protected:
  Wrapper() = default;
  explicit Wrapper(NodePtr node) noexcept : node_(std::move(node)) {}

  NodePtr node_;
};

}  // namespace detail
}  // namespace teleop::transport
